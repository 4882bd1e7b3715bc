"""argparse helpers: one `error:` line and exit status 2 for every usage mistake."""

from __future__ import annotations

import argparse
import math
import sys

__all__ = [
    "Parser",
    "positive_int",
    "nonneg_int",
    "positive_float",
    "nonneg_float",
    "seed_int",
    "unit_float",
]


class Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D401 - argparse hook
        sys.stderr.write(f"error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def _number(kind, text: str, ok, what: str):
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
    if not ok(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
    return value


def positive_int(text: str) -> int:
    return _number(int, text, lambda v: 0 < v <= 10**7, "a positive whole number")


def nonneg_int(text: str) -> int:
    return _number(int, text, lambda v: 0 <= v <= 10**7, "a whole number >= 0")


def seed_int(text: str) -> int:
    return _number(int, text, lambda v: 0 <= v < 2**63, "a seed (whole number >= 0)")


def positive_float(text: str) -> float:
    return _number(float, text, lambda v: math.isfinite(v) and v > 0, "a positive number")


def nonneg_float(text: str) -> float:
    return _number(float, text, lambda v: math.isfinite(v) and v >= 0, "a number >= 0")


def unit_float(text: str) -> float:
    return _number(float, text, lambda v: 0.0 <= v <= 1.0, "a number between 0 and 1")
