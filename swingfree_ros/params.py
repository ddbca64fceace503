"""Parameter declaration from the core's specs, and where the installed params/ directory is.

Every parameter is declared with its description, read-only (the nodes read them once, at
start-up) and with dynamic typing, so that ``cable_length:=1`` (an integer) is accepted where
a float is expected; the core's :func:`~swingfree_core.parameter_specs.validate` then checks
kind and range. A name given on the command line or in a params file that the node does not
have is refused with the closest valid name.
"""

from __future__ import annotations

from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from swingfree_core.errors import ConfigError
from swingfree_core.parameter_specs import Param, unknown_names, validate
from swingfree_core.resources import params_dir

__all__ = ['declare_parameters', 'params_dir', 'default_psi_file', 'resolve_psi_file',
           'DEFAULT_PSI']


def declare_parameters(node: Node, spec: dict[str, Param]) -> dict:
    """Declare every parameter of ``spec`` and return the checked values.

    Raises :class:`ConfigError` (one line naming the parameter and its range) for a value
    out of range or of the wrong kind, and for an unknown parameter name.
    """
    raw = {}
    for name, param in spec.items():
        descriptor = ParameterDescriptor(description=param.description, read_only=True,
                                         dynamic_typing=True)
        node.declare_parameter(name, param.default, descriptor)
        raw[name] = node.get_parameter(name).value
    # rclpy keeps the overrides of the command line and params files; those that match no
    # declared parameter would otherwise be ignored without a word.
    problem = unknown_names(spec, getattr(node, '_parameter_overrides', {}))
    if problem:
        raise ConfigError(f'{problem} (node {node.get_name()})')
    return validate(spec, raw)


#: The installed psi file used when ``psi_file`` is empty.
DEFAULT_PSI = 'psi_3d.yaml'


def default_psi_file(name: str) -> Path:
    return params_dir() / name


def resolve_psi_file(name: str) -> str:
    """``psi_file`` as a path: empty is :data:`DEFAULT_PSI`; a bare name that is not a file
    here is looked up among the installed params (``psi_coupled.yaml``)."""
    if not name:
        return str(default_psi_file(DEFAULT_PSI))
    path = Path(name)
    if not path.exists() and path.parent == Path('.') and default_psi_file(name).exists():
        return str(default_psi_file(name))
    return name
