"""A Kalman filter for the vehicle and its swinging load, from stamped mocap positions.

Model, per horizontal axis, the linear pendulum on an accelerating pivot (small angles)::

    p' = v,  v' = a,  a' = jerk noise,  w' = noise,
    theta'' = (w_x - a_x - g theta) / L  (x axis),   phi'' = (w_y - a_y - g phi) / L  (y axis),

where ``w`` is a force on the load per unit mass (wind): the load hangs still at the angle
``w / g``. Swing-rate noise stands for what the model does not know (knocks, gusts, a wrong
cable). The vertical axis is ``p, v, a`` alone. The axes decouple: three small filters.

Measurements, each applied at its stamp (the capture time):

* the vehicle position;
* the load position, ``p + L (cos(phi) sin(theta), sin(phi))`` horizontally, linearized
  about the estimate (an extended Kalman update). Taking the load's position rather than an
  angle computed from both bodies keeps the two measurements' noises independent, as they
  are;
* the commanded acceleration, as a loose measurement of the real one. Without it the
  acceleration, and through it the swing rates, would carry the noise of a second
  derivative of the positions.

:meth:`SwingKalmanFilter.state_at` predicts to any later time, through the commands sent
since the latest pose: that is the latency compensation. A measurement whose innovation is
implausible (chi-square gate) is refused; after ``reset_after`` seconds of refusals the
filter restarts what was refused and takes the next one, so it can never lock itself out.
Without measurements it keeps predicting (dropouts). The mocap's position noise is learnt
from the innovations, with ``position_std`` as its floor. The cable length ``L`` is measured too:
the median of recent vehicle-load distances of the same mocap frame.

World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from ..defaults import GRAVITY_M_S2
from .state import STATE_DIM

__all__ = ['KalmanSettings', 'SwingKalmanFilter']

# Chi-square quantile with 1 - 1e-4 probability: 3 dof (a position), 2 dof (two angles).
_GATE = {3: 21.11, 2: 18.42}


@dataclass(frozen=True)
class KalmanSettings:
    """Noise levels of the filter.

    position_std [m]: mocap position noise per coordinate; jerk_psd [m^2/s^5]: how fast the
    vehicle's acceleration may change; swing_psd [rad^2/s^3]: unmodelled swing-rate change
    (knocks, gusts); wind_psd [m^2/s^5]: how fast the wind force may change;
    reset_after [s]: refusals this long reopen the covariance; command_std [m/s^2]: how far
    the real acceleration may be from the commanded one; noise_learning_rate: weight of
    each innovation in the learnt position noise (position_std is its floor);
    cable_samples: vehicle-load distances in the cable-length median.
    """

    position_std: float = 0.001
    jerk_psd: float = 400.0
    swing_psd: float = 0.005
    wind_psd: float = 0.01
    reset_after: float = 0.05
    command_std: float = 0.5
    noise_learning_rate: float = 0.005
    cable_samples: int = 200


@dataclass
class _Axis:
    """One axis: states ``[p, v, a]`` or ``[p, v, a, angle, rate, wind]``."""

    x: np.ndarray
    P: np.ndarray
    swing: bool
    cache: dict = field(default_factory=dict)


def _initial_covariance(swing: bool, position_std: float) -> np.ndarray:
    """Covariance of a fresh axis: position known to the mocap's noise, velocity to 1 m/s,
    acceleration to 5 m/s^2, angle to 0.3 rad, rate to 1 rad/s, wind to 1 m/s^2."""
    diag = [position_std ** 2, 1.0, 25.0] + ([0.1, 1.0, 1.0] if swing else [])
    return np.diag(diag)


class SwingKalmanFilter:
    """Estimates the 10-D state (p, v, eta, eta_dot) from stamped vehicle and load poses.

    Parameters
    ----------
    cable_length : the length assumed until mocap has measured it [m]
    settings : :class:`KalmanSettings`
    """

    def __init__(self, cable_length: float, settings: KalmanSettings = KalmanSettings(),
                 gravity: float = GRAVITY_M_S2) -> None:
        self.settings = settings
        self.gravity = float(gravity)
        self.nominal_cable = float(cable_length)
        self._distances: deque[float] = deque(maxlen=settings.cable_samples)
        self._cable = self.nominal_cable
        self.position_variance = settings.position_std ** 2  # learnt: see _adapt_noise
        self._new_distances = 0
        self.time: float | None = None  # stamp the estimate is at [s]
        self._axes: list[_Axis] | None = None
        self._vehicle: tuple[float, np.ndarray] | None = None  # last accepted vehicle sample
        self._refusing_since: dict[str, float] = {}
        self._commands: deque[tuple[float, np.ndarray]] = deque(maxlen=500)
        self.refused = 0   # measurements refused by the gate
        self.resets = 0    # restarts after refusing for reset_after
        self.updates = 0

    # Model ----------------------------------------------------------------------------
    @property
    def cable_length(self) -> float:
        """Measured cable length [m] (median of recent vehicle-load distances), or the
        assumed one before any pair."""
        return self._cable

    def _matrices(self, axis: _Axis, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Discrete transition and process noise over ``dt`` (Van Loan), cached per dt."""
        length = self.cable_length
        # Steps are taken to 0.1 ms (a 0.6 Hz pendulum does not notice), so that the few
        # step lengths that occur are computed once.
        dt = round(dt, 4)
        key = (dt, round(length, 4))
        found = axis.cache.get(key)
        if found is not None:
            return found
        n = len(axis.x)
        A = np.zeros((n, n))
        A[0, 1] = A[1, 2] = 1.0
        Qc = np.zeros((n, n))
        Qc[2, 2] = self.settings.jerk_psd
        if axis.swing:
            A[3, 4] = 1.0
            A[4, 2] = -1.0 / length
            A[4, 3] = -self.gravity / length
            A[4, 5] = 1.0 / length
            Qc[4, 4] = self.settings.swing_psd
            Qc[5, 5] = self.settings.wind_psd
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n] = -A
        M[:n, n:] = Qc
        M[n:, n:] = A.T
        E = expm(M * dt)
        F = E[n:, n:].T
        Q = F @ E[:n, n:]
        Q = 0.5 * (Q + Q.T)
        if len(axis.cache) > 2048:
            axis.cache.clear()
        axis.cache[key] = (F, Q)
        return F, Q

    def _start(self, stamp: float, position: np.ndarray) -> None:
        std = self.settings.position_std
        self._axes = [_Axis(np.array([position[k], 0, 0, 0, 0, 0], float),
                            _initial_covariance(True, std), True) for k in range(2)]
        self._axes.append(_Axis(np.array([position[2], 0, 0], float),
                                _initial_covariance(False, std), False))
        self.time = stamp
        self._refusing_since = {}

    def _propagate(self, axes: list[_Axis], t_from: float, t_to: float,
                   commands) -> None:
        """Move ``axes`` from ``t_from`` to ``t_to``, applying the commands stamped in
        between at their stamps."""
        t = t_from
        for stamp, a in commands:
            if stamp > t_to:
                break
            if stamp > t:
                self._transition(axes, stamp - t)
                t = stamp
            self._apply_command(axes, a)
        if t_to > t:
            self._transition(axes, t_to - t)

    def _transition(self, axes: list[_Axis], dt: float) -> None:
        for axis in axes:
            F, Q = self._matrices(axis, dt)
            axis.x = F @ axis.x
            axis.P = F @ axis.P @ F.T + Q

    def _predict_to(self, stamp: float) -> None:
        assert self._axes is not None and self.time is not None
        if stamp <= self.time:
            return
        due = []
        while self._commands and self._commands[0][0] <= stamp:
            c = self._commands.popleft()
            if c[0] >= self.time:
                due.append(c)
        self._propagate(self._axes, self.time, stamp, due)
        self.time = stamp

    # Measurements ---------------------------------------------------------------------
    def _update(self, rows: list[tuple[int, np.ndarray, float, float]], dof: int,
                stamp: float, kind: str) -> bool:
        """Apply scalar measurements ``(axis, H row, innovation, variance)`` together if their
        joint innovation passes the gate. Refusals of one ``kind`` lasting ``reset_after``
        restart what it measures (the vehicle at the measured position, at rest; the swing at
        zero) with an open covariance, so the next measurement is taken: a knock or a real
        jump is followed within ``reset_after``, a lone outlier is not."""
        assert self._axes is not None
        d2 = 0.0
        excess = []
        for a, h, innovation, var in rows:
            axis = self._axes[a]
            predicted = float(h @ axis.P @ h)
            d2 += innovation ** 2 / (predicted + var)
            excess.append(innovation ** 2 - predicted)
        if kind != 'command' and math.isfinite(d2):
            self._adapt_noise(excess)
        if not d2 <= _GATE[dof]:  # NaN fails too
            since = self._refusing_since.setdefault(kind, stamp)
            if not (stamp - since >= self.settings.reset_after and math.isfinite(d2)):
                self.refused += 1
                return False
            # Locked out: restart what this kind measures, and judge the next one afresh.
            self.resets += 1
            for a, _, innovation, _ in rows:
                axis = self._axes[a]
                axis.P = _initial_covariance(axis.swing, self.settings.position_std)
                if kind == 'load':
                    axis.x[3:] = 0.0
                elif kind == 'vehicle':
                    axis.x[0] += innovation
                    axis.x[1:] = 0.0
            self._refusing_since.pop(kind, None)
            return False
        self._refusing_since.pop(kind, None)
        for a, h, innovation, var in rows:
            axis = self._axes[a]
            ph = axis.P @ h
            gain = ph / (float(h @ ph) + var)
            axis.x = axis.x + gain * innovation
            axis.P = axis.P - np.outer(gain, ph)
            axis.P = 0.5 * (axis.P + axis.P.T)
        self.updates += 1
        return True

    def _adapt_noise(self, excess: list[float]) -> None:
        """Learn the mocap's real position noise from the innovations (what is left of
        their square once the prediction's own uncertainty is taken out), never below
        ``position_std``: a filter told 1 mm on a 3 mm mocap would trust it three times
        too much. Each sample is capped, so that outliers barely move it."""
        floor = self.settings.position_std ** 2
        r = self.position_variance
        for e in excess:
            sample = min(max(e, floor), 25.0 * r)
            r += self.settings.noise_learning_rate * (sample - r)
        self.position_variance = max(r, floor)

    def add_vehicle(self, stamp: float, position) -> bool:
        """Vehicle position [m] captured at ``stamp`` [s]; False if refused (not finite,
        older than the estimate, or an outlier)."""
        p = np.asarray(position, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not math.isfinite(stamp):
            return False
        if self._axes is None:
            self._start(stamp, p)
            self._vehicle = (stamp, p)
            return True
        if self.time is None or stamp < self.time:
            return False
        self._predict_to(stamp)
        var = self.position_variance
        rows = []
        for k, axis in enumerate(self._axes):
            h = np.zeros(len(axis.x))
            h[0] = 1.0
            rows.append((k, h, float(p[k] - axis.x[0]), var))
        ok = self._update(rows, 3, stamp, 'vehicle')
        if ok:
            self._vehicle = (stamp, p)
        return ok

    def add_acceleration(self, stamp: float, acceleration) -> bool:
        """The acceleration the vehicle was commanded at ``stamp`` [m/s^2] (the setpoint's
        feed-forward). It is taken as a measurement of the real acceleration, with standard
        deviation ``command_std`` (the autopilot's own corrections and lag), once the
        estimate reaches ``stamp``; commands newer than the latest pose also carry the
        prediction of :meth:`state_at` over the mocap's latency. They steady the swing
        rates, which from positions alone inherit the noise of a second derivative."""
        a = np.asarray(acceleration, float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or not math.isfinite(stamp):
            return False
        if self._commands and stamp < self._commands[-1][0]:
            return False
        self._commands.append((float(stamp), a.copy()))
        return True

    def _apply_command(self, axes: list[_Axis], a: np.ndarray) -> None:
        var = self.settings.command_std ** 2
        for k, axis in enumerate(axes):
            ph = axis.P[:, 2]
            gain = ph / (axis.P[2, 2] + var)
            axis.x = axis.x + gain * (a[k] - axis.x[2])
            axis.P = axis.P - np.outer(gain, ph)
            axis.P = 0.5 * (axis.P + axis.P.T)

    def add_load(self, stamp: float, position) -> bool:
        """Load position [m] captured at ``stamp`` [s]; False if refused."""
        q = np.asarray(position, float)
        if self._axes is None or self.time is None or q.shape != (3,) \
                or not np.all(np.isfinite(q)) or not math.isfinite(stamp) or stamp < self.time:
            return False
        if self._vehicle is not None and abs(self._vehicle[0] - stamp) < 1e-6:
            # The same mocap frame: this pair measures the cable.
            distance = float(np.linalg.norm(q - self._vehicle[1]))
            if 0.2 < distance / self.nominal_cable < 5.0:
                self._distances.append(distance)
                self._new_distances += 1
                # The median is refreshed every 10 pairs: the cable does not change fast.
                if len(self._distances) >= 5 and self._new_distances >= 10:
                    self._cable = float(np.median(self._distances))
                    self._new_distances = 0
        self._predict_to(stamp)
        x_axis, y_axis = self._axes[0], self._axes[1]
        theta, phi = x_axis.x[3], y_axis.x[3]
        length = self.cable_length
        hx = np.zeros(6)
        hx[0], hx[3] = 1.0, length * math.cos(phi) * math.cos(theta)
        hy = np.zeros(6)
        hy[0], hy[3] = 1.0, length * math.cos(phi)
        predicted_x = x_axis.x[0] + length * math.cos(phi) * math.sin(theta)
        predicted_y = y_axis.x[0] + length * math.sin(phi)
        var = self.position_variance
        return self._update([(0, hx, float(q[0] - predicted_x), var),
                             (1, hy, float(q[1] - predicted_y), var)], 2, stamp, 'load')

    # Output ---------------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        return self._axes is not None and self.updates > 0

    def state_at(self, t: float) -> np.ndarray:
        """The 10-D state predicted to time ``t`` [s] (at least the estimate's own time),
        with the commands sent since the latest pose; the filter itself is not changed."""
        if self._axes is None or self.time is None:
            raise ValueError('no measurement yet')
        axes = [_Axis(axis.x.copy(), axis.P.copy(), axis.swing, axis.cache)
                for axis in self._axes]
        pending = [c for c in self._commands if c[0] >= self.time]
        self._propagate(axes, self.time, max(t, self.time), pending)
        x, y, z = (axis.x for axis in axes)
        out = np.empty(STATE_DIM)
        out[0:3] = x[0], y[0], z[0]
        out[3:6] = x[1], y[1], z[1]
        out[6:8] = y[3], x[3]      # (phi, theta)
        out[8:10] = y[4], x[4]
        return out

    def swing_at(self, t: float) -> np.ndarray:
        """(phi, theta, phi_dot, theta_dot) at ``t`` about the angles the load would hang
        still at in the estimated wind: the swing a controller should damp [rad, rad/s]."""
        swing = self.state_at(t)[6:10]
        swing[:2] -= self.equilibrium()
        return swing

    def equilibrium(self) -> np.ndarray:
        """(phi, theta) the load would hang still at in the estimated wind [rad]."""
        if self._axes is None:
            return np.zeros(2)
        return np.array([self._axes[1].x[5], self._axes[0].x[5]]) / self.gravity

    def swing_std(self) -> np.ndarray:
        """Standard deviations of (phi, theta, phi_dot, theta_dot) now [rad, rad/s]."""
        if self._axes is None:
            return np.full(4, math.inf)
        x, y = self._axes[0], self._axes[1]
        return np.sqrt([y.P[3, 3], x.P[3, 3], y.P[4, 4], x.P[4, 4]])
