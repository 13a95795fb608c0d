"""TOML text written by hand: strings escaped, numbers read back exactly.

The machine files and the geometry files are written with these (the standard
library reads TOML but does not write it).

Examples
--------
>>> print(toml_value('a "quoted" name'), toml_list([1, 0.5]))
"a \\"quoted\\" name" [1, 0.5]
"""

from __future__ import annotations

import numpy as np

from ..errors import MachineError

__all__ = ["toml_string", "toml_value", "toml_list"]

_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n",
            "\f": "\\f", "\r": "\\r"}


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string: quotes, backslashes and every character that
    is not printable escaped (control characters; U+0085, U+2028 and U+2029, which
    some editors take for line breaks; format characters such as the bidirectional
    override U+202E, which would reorder the file's text on screen); anything else
    as it is, in UTF-8."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif not ch.isprintable():
            out.append(f"\\u{code:04X}" if code <= 0xFFFF else f"\\U{code:08X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(value) -> str:
    """A string, an integer or a float as a TOML value (floats by ``repr``: read
    back exactly)."""
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (bool, np.bool_)):  # pragma: no cover - refused by Joint
        raise MachineError(f"cannot write {value!r}")
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return repr(float(value))


def toml_list(values) -> str:
    """A TOML array of numbers, each as :func:`toml_value` writes it."""
    return "[" + ", ".join(toml_value(v) for v in values) + "]"
