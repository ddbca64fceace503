"""Parameter declaration with descriptors, and where the installed params/ directory is."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

__all__ = ['declare_parameters', 'params_dir', 'default_psi_file']


def declare_parameters(node: Node, spec: dict[str, tuple]) -> dict:
    """Declare every ``name: (default, description)`` and return the current values."""
    values = {}
    for name, (default, description) in spec.items():
        node.declare_parameter(name, default, ParameterDescriptor(description=description))
        values[name] = node.get_parameter(name).value
    return values


def params_dir() -> Path:
    """``share/swingfree_ros/params`` of the install, else the source tree's ``params/``."""
    candidates = []
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / 'share' / 'swingfree_ros' / 'params')
    candidates.append(Path(sys.prefix) / 'share' / 'swingfree_ros' / 'params')
    candidates.append(Path(__file__).resolve().parents[1] / 'params')
    for path in candidates:
        if (path / 'psi_3d.yaml').is_file():
            return path
    return candidates[-1]


def default_psi_file(name: str) -> Path:
    return params_dir() / name
