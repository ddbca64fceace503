"""One error base for everything the project raises on purpose.

Every error a user can cause (a bad file, a bad parameter, a request that cannot be planned,
an unreadable log) is a :class:`SwingfreeError` whose message is one line meant for the user.
Handlers catch :class:`SwingfreeError`, never bare ``ValueError``: anything else is a bug and
keeps its traceback. The subclasses also derive from ``ValueError`` so that callers written
against version 0.2.0 still catch them.
"""

from __future__ import annotations

__all__ = ['SwingfreeError', 'ConfigError']


class SwingfreeError(Exception):
    """Base of the project's own errors; ``str(exc)`` is one line for the user."""


class ConfigError(SwingfreeError, ValueError):
    """A parameter, option or configuration value outside what it may be."""
