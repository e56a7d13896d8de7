"""Cheap argument checks shared by the models and the integrators (clear ValueErrors)."""

import math

import numpy as np

_REAL_KINDS = "biuf"
_FLOAT64 = np.dtype(np.float64)  # native float64 (other byte orders take the as_vector path)


def as_vector(value, n: int, name: str) -> np.ndarray:
    """Return ``value`` as a fresh finite float array of shape (n,), or raise ValueError."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be {n} real numbers: {error}") from None
    if array.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


def unpack3(value, name: str) -> tuple:
    """Return the three finite floats of a (3,) vector (fast path for the closed form)."""
    if type(value) is np.ndarray and value.shape == (3,) and value.dtype.kind in _REAL_KINDS:
        a, b, c = value.tolist()
    else:
        a, b, c = as_vector(value, 3, name).tolist()
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        raise ValueError(f"{name} must be finite, got {[a, b, c]}")
    return float(a), float(b), float(c)


def body_index(body, body_names: tuple) -> int:
    """Index of a body given by name or by index into ``body_names``."""
    if isinstance(body, str):
        try:
            return body_names.index(body)
        except ValueError:
            raise ValueError(f"unknown body {body!r}; bodies are {list(body_names)}") from None
    if isinstance(body, (int, np.integer)) and not isinstance(body, bool):
        if 0 <= body < len(body_names):
            return int(body)
        raise ValueError(f"body index {body} out of range 0..{len(body_names) - 1}")
    raise ValueError(f"body must be a name or an index, got {body!r}")


def read_only(array: np.ndarray) -> np.ndarray:
    """Mark an array as read-only so a caller cannot corrupt a model's parameters."""
    array = np.array(array, dtype=float)
    array.flags.writeable = False
    return array


def fast_vector(value, n: int, name: str) -> np.ndarray:
    """Like ``as_vector`` but returns a finite native float64 (n,) ndarray as it is (the caller
    must never mutate it)."""
    if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (n,):
        # value . value is finite for every finite value below 1e154 (ndarray.dot: ~0.3 us)
        if math.isfinite(value.dot(value)) or np.isfinite(value).all():
            return value
        raise ValueError(f"{name} must be finite, got {value.tolist()}")
    return as_vector(value, n, name)
