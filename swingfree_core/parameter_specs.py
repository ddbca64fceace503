"""Typed, range-checked parameters: what a node accepts, said once with its unit and range.

Each :class:`Param` has a default, a description, a kind (``float``, ``int``, ``str``,
``vec3``, ``vec2``, ``trial``: 'mean' or an index) and, for numbers, an allowed closed
range. :func:`validate` turns raw values (as ROS hands them over: an integer where a float is
expected is fine) into checked ones, or raises :class:`~swingfree_core.errors.ConfigError`
with one line naming the parameter and what it may be. Unknown names are refused with the
closest valid one.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

from .errors import ConfigError

__all__ = ['Param', 'validate', 'unknown_names', 'defaults_of', 'thread_priority']


@dataclass(frozen=True)
class Param:
    """One parameter: default, description (with its unit), kind and allowed range."""

    default: object
    description: str
    kind: str = 'float'
    minimum: float = -math.inf
    maximum: float = math.inf
    choices: tuple[str, ...] = ()  # the allowed values of a 'str' parameter, if limited
    nan_means: str = ''  # for a 'float' that may be NaN: what NaN stands for

    def range_text(self) -> str:
        lo = '' if self.minimum == -math.inf else f'{self.minimum:g}'
        hi = '' if self.maximum == math.inf else f'{self.maximum:g}'
        if lo and hi:
            return f'from {lo} to {hi}'
        return f'at least {lo}' if lo else f'at most {hi}' if hi else 'any finite number'

    def check(self, name: str, value):
        """The value converted to the parameter's kind, or ConfigError."""
        if self.kind == 'trial':
            if value == 'mean':
                return value
            if isinstance(value, str) and value.isdigit():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"parameter {name!r} must be 'mean' or a trial index >= 0, "
                                  f'got {value!r}')
            return value
        if self.kind == 'str':
            if not isinstance(value, str):
                raise ConfigError(f'parameter {name!r} must be a string, got {value!r}')
            if self.choices and value not in self.choices:
                allowed = ', '.join(repr(c) for c in self.choices)
                raise ConfigError(f'parameter {name!r} must be one of {allowed}, got {value!r}')
            return value
        if self.kind in ('vec3', 'vec2'):
            n = int(self.kind[-1])
            if not isinstance(value, (list, tuple)) or len(value) != n:
                raise ConfigError(f'parameter {name!r} must be a list of {n} numbers, '
                                  f'got {value!r}')
            return [self._number(name, v, element=True) for v in value]
        return self._number(name, value)

    def _number(self, name: str, value, element: bool = False):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'parameter {name!r} must be a number, got {value!r}')
        if self.kind == 'int':
            if float(value) != int(value):
                raise ConfigError(f'parameter {name!r} must be an integer, got {value!r}')
            value = int(value)
        else:
            value = float(value)
            if math.isnan(value) and self.nan_means and not element:
                return value
        if not math.isfinite(value) or not self.minimum <= value <= self.maximum:
            what = 'each component' if element else 'it'
            raise ConfigError(f'parameter {name!r} = {value:g} is out of range: {what} must be '
                              f'{self.range_text()} ({self.description})')
        return value


def thread_priority(default: int, loop: str) -> Param:
    """The SCHED_FIFO priority of a node's fixed-rate ``loop`` thread (1-99; 0: the normal
    scheduler)."""
    return Param(default, f'SCHED_FIFO priority of the {loop} thread, 1-99, where the system '
                          'permits it (else a warning and normal priority); 0: normal '
                          'scheduling', 'int', minimum=0, maximum=99)


def defaults_of(spec: dict[str, Param]) -> dict:
    return {name: p.default for name, p in spec.items()}


def validate(spec: dict[str, Param], values: dict) -> dict:
    """Checked values of every parameter of ``spec`` (missing ones take their default)."""
    return {name: p.check(name, values.get(name, p.default)) for name, p in spec.items()}


def unknown_names(spec: dict[str, Param], names, ignore=('use_sim_time',)) -> str | None:
    """A one-line complaint about the first name that is not a parameter, with the closest
    valid one; None if every name is known."""
    for name in names:
        if name in spec or name in ignore:
            continue
        close = difflib.get_close_matches(name, list(spec), n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else \
            f"; known parameters: {', '.join(sorted(spec))}"
        return f'unknown parameter {name!r}{hint}'
    return None
