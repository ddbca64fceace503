"""What every model, simulator and plant offers: the :class:`Dynamics` protocol."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .state import LoadParams

__all__ = ['Dynamics']


@runtime_checkable
class Dynamics(Protocol):
    """A discrete-time model of the vehicle and its load.

    Attributes
    ----------
    tau : step [s]; each action is held for one step
    load : the cable and gravity it simulates
    is_affine : True when the next state is affine in the action (the exact argmax needs it)
    name : short label used in reports and on the command line
    """

    tau: float
    load: LoadParams
    is_affine: bool
    name: str

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Next states (..., 10) from states (..., 10) and accelerations (..., 3) [m/s^2],
        vectorized over leading axes that broadcast (see :mod:`.state` for the layout)."""
        ...
