"""What the commands share: bad command-line input becomes one line and exit status 2."""

from __future__ import annotations

import argparse
from typing import NoReturn


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are UsageErrors (the command prints them in one line)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)
