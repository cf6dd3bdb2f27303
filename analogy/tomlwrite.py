"""Writing TOML text: the one writer of the generator's task files and the knowledge text format.

Small functions that each turn one Python value into TOML text which
``tomllib`` reads back exactly:

- :func:`toml_string`: a basic string, quotes, backslashes and control characters escaped;
- :func:`toml_float`: ``repr`` of a finite float (reads back bit-identical;
  TOML accepts ``1e+16`` and ``-0.0``);
- :func:`toml_key`: a bare key where TOML allows one, else a quoted key;
- :func:`toml_value`: str, bool, int, float (numpy scalars too), lists and
  dicts (inline tables) of these;
- :func:`float_array`: ``[1.0, 2.5, -0.0]``, every element written as a float;
- :func:`inline_table`: ``{ a = 1, b = 2 }`` (``padded``) or ``{a = 1, b = 2}``.

Formatting is fixed (no options that depend on the value), so the same value
always gives the same bytes. Non-finite numbers are refused
(:class:`analogy.errors.BadValueError`): TOML's ``inf`` / ``nan`` are never
what a scene or an example means.
"""

from __future__ import annotations

import math
import re

import numpy as np

from .errors import BadValueError

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def toml_string(value: str) -> str:
    """A TOML basic string for ``value``: quotes, backslashes and control characters escaped."""
    out = []
    for ch in value:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_float(value) -> str:
    """``repr`` of a finite float: reads back bit-identical. BadValueError for inf or NaN."""
    value = float(value)
    if not math.isfinite(value):
        raise BadValueError(f"cannot write the non-finite number {value} as TOML")
    return repr(value)


def toml_key(key: str) -> str:
    """``key`` bare when it is ASCII letters, digits, ``_`` and ``-`` only (TOML's bare keys), else quoted."""
    return key if _BARE_KEY.fullmatch(key) else toml_string(key)


def float_array(values) -> str:
    """``[x, y, ...]`` with every element written by :func:`toml_float`."""
    return "[" + ", ".join(toml_float(v) for v in values) + "]"


def inline_table(items, padded: bool = True) -> str:
    """``{ k = v, ... }`` (``padded``) or ``{k = v, ...}`` of a dict or (key, value) pairs, in order."""
    pairs = items.items() if isinstance(items, dict) else items
    body = ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in pairs)
    return "{ " + body + " }" if padded else "{" + body + "}"


def toml_value(value) -> str:
    """TOML text of a str, bool, int, float, list / tuple or dict (inline table, padded) of these."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return toml_float(value)
    if isinstance(value, dict):
        return inline_table(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise BadValueError(f"cannot write {type(value).__name__} value {value!r} as TOML")
