"""argparse helpers: one `error:` line and exit status 2 for every usage mistake."""

from __future__ import annotations

import argparse
import math
import sys

__all__ = [
    "Parser",
    "DefaultsFormatter",
    "Deprecated",
    "positive_int",
    "nonneg_int",
    "positive_float",
    "nonneg_float",
    "seed_int",
    "unit_float",
]


class DefaultsFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, unless the text already says it or there is
    none to show (argparse's ArgumentDefaultsHelpFormatter also prints "None")."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        shown = default not in (None, False, argparse.SUPPRESS) and action.option_strings
        if shown and "default" not in text:
            value = " ".join(map(str, default)) if isinstance(default, tuple | list) else default
            if f"({value})" not in text:
                text += f" (default: {value})"
        return text


class Deprecated(argparse.Action):
    """An old spelling kept working: stores into the new option's dest with a warning;
    ``convert`` maps the old meaning onto the new one (stored as ``DEST_convert``)."""

    def __init__(self, option_strings, dest, new: str = "", **kwargs):
        self.new = new
        kwargs.setdefault("help", argparse.SUPPRESS)
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        sys.stderr.write(f"warning: {option_string} is deprecated; use {self.new}\n")
        setattr(namespace, self.dest, values)


class Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*args, **kwargs)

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
