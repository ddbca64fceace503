"""The MuJoCo quadrotor as a :class:`~swingfree_core.dynamics.protocol.Dynamics` simulator, so
Table II, the baselines and the mission run on it like on the paper's models.

Each step holds the action for ``tau`` through the node's 50 Hz setpoint interface: the
setpoint is the planning model's reference (position and velocity integrated from the
actions so far, from the first state seen) with the action as acceleration feed-forward,
and the cascade flies it. The next state returned is the plant's true one.

A physics plant has state that a 10-vector does not hold (attitude, rotor thrusts, the
controller's integrals): the simulator keeps one vehicle per trajectory, recognised by the
state it last returned. A state it has not returned starts a new vehicle there, at rest in
attitude and hovering.
"""

from __future__ import annotations

import numpy as np

from ..dynamics.state import ETA, ETA_DOT, LoadParams, P, V
from .cascade import CascadeGains
from .mujoco_vehicle import MujocoVehicle
from .quadrotor import QuadrotorParams

__all__ = ['MujocoModel']


class MujocoModel:
    """Dynamics on the MuJoCo plant (not affine: the greedy argmax treats it as a black box
    only through the states it returns)."""

    is_affine = False
    name = 'mujoco'

    def __init__(self, load: LoadParams = LoadParams(), tau: float = 0.02,
                 params: QuadrotorParams | None = None,
                 gains: CascadeGains = CascadeGains()) -> None:
        self.load, self.tau = load, float(tau)
        self.params, self.gains = params, gains
        self._vehicles: dict[bytes, tuple[MujocoVehicle, np.ndarray, np.ndarray]] = {}
        self.vehicles_started = 0

    def _vehicle_for(self, state: np.ndarray):
        key = state.tobytes()
        if key in self._vehicles:
            return self._vehicles.pop(key)
        vehicle = MujocoVehicle(position=state[P], swing=state[ETA], load=self.load,
                                params=self.params, gains=self.gains)
        vehicle.set_velocity(state[V], state[ETA_DOT])
        self.vehicles_started += 1
        return vehicle, state[P].copy(), state[V].copy()

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        states = np.asarray(states, float)
        actions = np.broadcast_to(np.asarray(actions, float), states.shape[:-1] + (3,))
        flat_s, flat_a = states.reshape(-1, 10), actions.reshape(-1, 3)
        out = np.empty_like(flat_s)
        for i, (s, a) in enumerate(zip(flat_s, flat_a)):
            vehicle, ref_p, ref_v = self._vehicle_for(s)
            vehicle.command(ref_p, ref_v, a)
            vehicle.advance(self.tau)
            ref_p = ref_p + self.tau * ref_v + 0.5 * self.tau ** 2 * a
            ref_v = ref_v + self.tau * a
            out[i] = vehicle.state
            self._vehicles[out[i].tobytes()] = (vehicle, ref_p, ref_v)
        return out.reshape(states.shape)
