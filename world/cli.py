"""What the commands share: bad command-line input becomes one line and exit status 2."""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any, NoReturn


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


# What argparse takes for a negative number (a value, not an option) besides '-5' and '-0.5': the
# other ways Python writes a float, '-1e308', '-5.', '-inf', '-nan'.
NEGATIVE_NUMBER = re.compile(
    r"^-(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|inf|infinity|nan)$", re.IGNORECASE
)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are UsageErrors (the command prints them in one line), and that
    reads '--option -1e308' as the option with a negative number, never as a second option."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER  # argparse's own: only -5 and -0.5

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def one_line(message: object) -> str:
    """A message as one line of text: control characters (a newline or an escape in a path the user
    typed) are shown escaped, as Python writes them in a string, instead of breaking the line."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in str(message))


def error(prog: str, message: object) -> None:
    """Report a command's error in one line on stderr: `prog: error: message`."""
    print(f"{prog}: error: {one_line(message)}", file=sys.stderr)


def note(prog: str, message: object) -> None:
    """Tell the user something in one line on stderr (an interruption): `prog: message`."""
    print(f"{prog}: {one_line(message)}", file=sys.stderr)


MAX_SEED = 2**63 - 1  # seeds of every command (numpy's SeedSequence takes larger ones; a C long does not)


def check_seeds(flag: str, first: int, count: int = 1) -> None:
    """UsageError unless seeds first .. first + count - 1 are all seeds (0 to 2**63 - 1)."""
    if not 0 <= first <= MAX_SEED + 1 - count:
        last = (
            "2**63 - 1"
            if count == 1
            else f"2**63 - {count:,} (the last of {count:,} seeds at most 2**63 - 1)"
        )
        raise UsageError(f"{flag} must be between 0 and {last}, got {first}")
