"""Potential-field control of redundant manipulators (paper section 4)."""
