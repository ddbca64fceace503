"""Argument types of the ``swingfree`` command line: each refuses a bad value with one line
naming the argument and its range (argparse adds the name), exit status 2."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .errors import ConfigError

__all__ = ['number_arg', 'trial_arg', 'check_writable', 'POSITION', 'SPEED', 'ANGLE_DEG',
           'COUNT']


def number_arg(lo: float, hi: float, kind=float):
    """An argparse type: a finite number from ``lo`` to ``hi``; anything else is one line
    naming the argument and its range (argparse adds the name), exit status 2."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
        if not math.isfinite(value) or not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f'{text} is out of range: must be from {lo:g} '
                                             f'to {hi:g}')
        return value
    return parse


POSITION = number_arg(-1e4, 1e4)       # [m]
SPEED = number_arg(-100.0, 100.0)      # [m/s]
ANGLE_DEG = number_arg(-80.0, 80.0)    # [deg]
COUNT = number_arg(1, 100_000, int)


def trial_arg(text: str) -> int | str:
    if text == 'mean':
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'mean' or a trial number, got {text!r}") \
            from None


def check_writable(path: Path) -> None:
    """ConfigError unless a file can be written at ``path`` (its directory is created)."""
    existed = path.exists()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, 'a'):
            pass
    except OSError as exc:
        raise ConfigError(f'--out {path}: cannot write there: {exc.strerror or exc}') from None
    if not existed:
        path.unlink()


