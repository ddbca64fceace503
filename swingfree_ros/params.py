"""Parameter declaration with descriptors, and where the installed params/ directory is."""

from __future__ import annotations

from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from swingfree_core.resources import params_dir

__all__ = ['declare_parameters', 'params_dir', 'default_psi_file']


def declare_parameters(node: Node, spec: dict[str, tuple]) -> dict:
    """Declare every ``name: (default, description)`` and return the current values."""
    values = {}
    for name, (default, description) in spec.items():
        node.declare_parameter(name, default, ParameterDescriptor(description=description))
        values[name] = node.get_parameter(name).value
    return values


def default_psi_file(name: str) -> Path:
    return params_dir() / name
