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


#: Longest problem text error_line keeps (PyYAML quotes the offending token in it).
MAX_PROBLEM_CHARS = 200


def error_line(error: Exception) -> str:
    """A YAML error as one bounded line: the problem and where, ``expected ',' or ']', but got
    ':' (line 4, column 11)`` (1-based, as an editor counts).  PyYAML's own text spans several
    lines (context, a quoted source line, a caret) and names the stream, not the file: the
    caller prefixes the file."""
    if isinstance(error, yaml.MarkedYAMLError) and error.problem_mark is not None:
        mark = error.problem_mark
        problem = " ".join(str(error.problem or "").split())[:MAX_PROBLEM_CHARS]
        return f"{problem or 'invalid YAML'} (line {mark.line + 1}, column {mark.column + 1})"
    return " ".join(str(error).split())[:MAX_PROBLEM_CHARS] or type(error).__name__
