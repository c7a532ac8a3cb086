"""argparse types for bounded numbers: one factory, so that every option says the same things
the same way ("--timeout: must be more than 0 and at most 1e+06 s, got -1")."""

from __future__ import annotations

import argparse
import math
from typing import Callable


def number(kind: type, low: float, high: float, what: str, unit: str = "", low_open: bool = False) \
        -> Callable[[str], float | int]:
    """A parser of ``kind`` (int or float) in [low, high] (or (low, high] with ``low_open``).
    Whole numbers may be written as 1e3."""

    def parse(text: str):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if kind is int:
            if not (math.isfinite(value) and value.is_integer()):
                raise argparse.ArgumentTypeError(f"expected {what} (a whole number), got {text!r}")
            value = int(value)
        below = value <= low if low_open else value < low
        if below or value > high or not math.isfinite(value):
            lo = f"more than {low:g}" if low_open else f"{low:g}"
            raise argparse.ArgumentTypeError(f"must be {lo} to {high:g}{unit}, got {text}")
        return value

    parse.__name__ = what.split()[-1]
    return parse


positive_seconds = number(float, 0, 1e6, "a number of seconds", " s", low_open=True)
hold_seconds = number(float, 0, 60, "a number of seconds", " s")
mavlink_id = number(int, 0, 255, "a MAVLink id")
retry_count = number(int, 0, 100, "a number of retries")
probability = number(float, 0, 1, "a probability")
item_seq = number(int, 0, 65535, "an item number")
metres = number(float, 0, 1000, "a distance in metres", " m")
turns = number(float, 0, 100, "a number of turns", " turns", low_open=True)
