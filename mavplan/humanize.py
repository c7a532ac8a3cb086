"""Numbers as messages show them: a sensible precision, scientific notation when huge or tiny.

A user's value is echoed in error messages so that they can find it in their file, but
``f"{1e300:.2f}"`` is a 300-digit string and ``str(10**40)`` a 41-digit one. These helpers keep
every number short: up to six significant digits, whole numbers without a fraction, and
anything of ten million or more (or below 1e-4) in scientific notation.
"""

from __future__ import annotations

import math
from typing import Any

SCIENTIFIC_ABOVE = 1e7
SCIENTIFIC_BELOW = 1e-4


def number(value: Any, digits: int = 6) -> str:
    """``2.011`` -> "2.011", ``1000.0`` -> "1000", ``1e300`` -> "1e+300", ``10**40`` -> "1e+40"."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return short_repr(value)
    if isinstance(value, int) and abs(value) < SCIENTIFIC_ABOVE:
        return str(value)
    try:
        x = float(value)
    except OverflowError:  # an int beyond float range
        sign = "-" if value < 0 else ""  # str() of a huge int is slow, or refused past 4300 digits
        return f"{sign}1e+{int(abs(value).bit_length() * math.log10(2))} (about)"
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if x == 0:
        return "0"
    if abs(x) >= SCIENTIFIC_ABOVE or abs(x) < SCIENTIFIC_BELOW:
        return f"{x:.{max(digits - 3, 1)}g}"
    if x.is_integer() or abs(x) >= 10 ** (digits - 1):
        return str(round(x))
    return f"{x:.{digits}g}"


def metres(value: Any) -> str:
    """A distance to the millimetre, as a map shows it: ``2.0111`` -> "2.011 m"."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) \
            and SCIENTIFIC_BELOW <= abs(value) < SCIENTIFIC_ABOVE:  # (false for nan and inf)
        text = f"{value:.3f}".rstrip("0").rstrip(".")
        if text not in ("0", "-0"):
            return f"{text} m"
    return f"{number(value)} m"


def degrees(value: Any) -> str:
    """A latitude or longitude to 1e-7 degrees (MAVLink's resolution), huge ones briefly."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and abs(value) < 1e4:
        return f"{value:.7f}"
    return number(value)


def point(xy: Any) -> str:
    """A local point: "(12.5, 40)" or "(1e+300, 10)"."""
    try:
        x, y = xy
    except (TypeError, ValueError):
        return short_repr(xy)
    return f"({metres(x)[:-2]}, {metres(y)[:-2]})"


def size(n: int) -> str:
    """A byte count: "512 bytes", "8 MB", "1.5 GB" (binary multiples, as memory is counted)."""
    for unit, scale in (("TB", 1 << 40), ("GB", 1 << 30), ("MB", 1 << 20), ("kB", 1 << 10)):
        if n >= scale:
            return f"{number(n / scale, 3)} {unit}"
    return f"{n} bytes"


def short_repr(value: Any, limit: int = 40) -> str:
    import reprlib

    r = reprlib.Repr()
    r.maxstring = r.maxother = limit
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = 4
    r.maxlevel = 2
    text = r.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


__all__ = ["number", "metres", "degrees", "point", "size", "short_repr"]
