"""The one YAML reader of rhothetaphi: PyYAML's safe loader plus YAML 1.2 floats.

PyYAML implements YAML 1.1, whose float pattern needs a dot and a signed exponent: ``1e-05``,
``1e5`` and ``1.0e5`` are read as *strings*, so a description with ``mass: 1e-05`` was refused
("must be a number").  ``safe_load`` adds an implicit resolver for the YAML 1.2 core-schema
floats with an exponent (``[-+]?(digits[.digits] | .digits)[eE][-+]?digits``); everything else
is exactly ``yaml.safe_load``.  Every YAML file the suite reads goes through it.
"""

import re

import yaml

YAMLError = yaml.YAMLError

_EXPONENT_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+)$"""
)


class SafeLoader(yaml.SafeLoader):
    """yaml.SafeLoader that also reads 1e-05, 1e5, 1.0e5, .5e3 as floats."""


# add_implicit_resolver on a subclass copies the parent's resolver table (PyYAML >= 5.1), so
# yaml.SafeLoader itself is left unchanged.
SafeLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789."))


def safe_load(stream):
    """``yaml.safe_load`` with YAML 1.2 exponent floats (raises yaml.YAMLError)."""
    return yaml.load(stream, Loader=SafeLoader)
