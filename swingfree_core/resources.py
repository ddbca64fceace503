"""Where the installed data lives: ``share/`` directories and the ``params/`` files.

Looked up in the order a user expects: the ament prefixes of a sourced ROS workspace
(``AMENT_PREFIX_PATH``), the Python environment's own ``share/`` (a pip install), then the
source tree this module was loaded from (an editable install or a checkout).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ['share_dirs', 'params_dir']

SOURCE_PARAMS = Path(__file__).resolve().parents[1] / 'params'


def share_dirs() -> list[Path]:
    """``<prefix>/share`` of every ament prefix, then of this Python environment."""
    dirs = [Path(p) / 'share' for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
            if p]
    dirs.append(Path(sys.prefix) / 'share')
    return dirs


def params_dir() -> Path:
    """The installed ``share/swingfree_ros/params``, else the source tree's ``params/``."""
    for share in share_dirs():
        path = share / 'swingfree_ros' / 'params'
        if (path / 'psi_3d.yaml').is_file():
            return path
    return SOURCE_PARAMS
