"""Reading the project's YAML files (psi files, training configs, missions) safely.

``yaml.safe_load`` still expands aliases, so a few lines of nested aliases (an "alias bomb")
grow into gigabytes. These files never need aliases: they are refused, with one line.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import ConfigError

__all__ = ['load_yaml']


class _NoAliasLoader(yaml.SafeLoader):
    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise ConfigError(f'YAML aliases are not allowed (line {mark.line + 1})')
        return super().compose_node(parent, index)


def load_yaml(path: str | Path, what: str = 'file'):
    """The parsed document of ``path``; ConfigError naming the file for a missing or unreadable
    file, invalid YAML or an alias."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read the {what}: {exc.strerror or exc}') from None
    try:
        return yaml.load(text, Loader=_NoAliasLoader)  # noqa: S506 - a SafeLoader subclass
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        raise ConfigError(f'{path}: not valid YAML{where}') from None
