"""The one exception type for bad input: the CLI turns it into `error: ...` and exit 2.

``excerpt`` is how a message quotes what it read from an untrusted file: a short plain
word (a misspelt action, a column name) is shown so the user can fix it; anything else
(a password hash, binary, a long line) is only described, never echoed.
"""

import re

__all__ = ["InputError", "excerpt", "excerpts", "one_line"]

_PLAIN = re.compile(r"[A-Za-z0-9_.+<>\- ]*")
EXCERPT_CHARS = 24  # the longest piece of input a message quotes
LINE_CHARS = 400  # the longest error line


class InputError(ValueError):
    """Bad input or parameters, worded for the user."""


def excerpt(text: object, limit: int = EXCERPT_CHARS, *, quote: bool = True) -> str:
    """``'word'`` for a short plain word of input, else a description without its content."""
    value = str(text)
    if len(value) <= limit and _PLAIN.fullmatch(value):
        return repr(value) if quote else value
    return f"(a value of {len(value)} characters, not shown)"


def one_line(message: str, limit: int = LINE_CHARS) -> str:
    """``message`` as one printable line of at most ``limit`` characters."""
    flat = "".join(ch if ch.isprintable() else " " for ch in message.replace("\n", " "))
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


def excerpts(items, shown: int = 6) -> str:
    """A few items of input, each through ``excerpt``: ``'a', 'b', ... (9 in all)``."""
    items = list(items)
    text = ", ".join(excerpt(i, quote=False) or "''" for i in items[:shown]) or "nothing"
    return text + (f", ... ({len(items)} in all)" if len(items) > shown else "")
