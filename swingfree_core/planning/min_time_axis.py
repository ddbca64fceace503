"""One axis' cone program of the minimum-time approach (:mod:`.min_time`): the least-effort
flight of a given number of steps to rest, within the action limit and a swing amplitude.

Why knots: the actions are piecewise linear between knots ``KNOT_STEPS`` steps apart
(first-order hold, :mod:`.min_time_layout`), not free at every step, and the states between
knots are affine in the knot before and the two knot actions: the program has about
``KNOT_STEPS`` times fewer variables and equality rows. The arrival still falls on any step
(the first block is the short one). The amplitude is first asked at the knots only, then
also at the steps between where the solution broke it, until none does
(:meth:`AxisProgram.solve`). The cone programs are most of a plan's cost; with 10-step
knots a plan from (-2,-2,1) under 10 deg took about a third of the time it took with free
actions at every step, and arrived two steps (0.04 s) later (``docs/benchmarks.md``). A
piecewise-linear action is also what a vehicle's attitude loop follows best.

One consequence: with free actions, a flight feasible in ``n`` steps is feasible in more
(from rest, wait a step first); on a grid of knots laid from the end that is not exact, so
the least number of steps the search of :mod:`.min_time` brackets is the least but for the
odd step.

States of the axis relative to the goal: ``(p, v, eta, eta_dot)`` for a horizontal axis,
``(p, v)`` for z; metres, seconds, radians, actions in m/s^2.
"""

from __future__ import annotations

import math

import clarabel
import numba
import numpy as np
import scipy.sparse as sp

from .min_time_layout import KNOT_STEPS, layout

__all__ = ['AxisProgram', 'lead_and_follower', 'warm_up']

#: Rounds of asking the amplitude where the last solution broke it, before asking it at
#: every step; and by how much [1] it may be broken (the solver's own tolerance).
_CUT_ROUNDS = 6
_CUT_TOLERANCE = 1e-5
#: How close to its bound [1] an axis' amplitude is where it binds (the steps the other
#: horizontal axis asks from its first solve: their active stretches mostly coincide).
_BINDING = 1e-3
#: How close [1, relative] two axes' starts and amplitudes must be to one scaled by the other
#: for one program to stand for both (:meth:`AxisProgram.scale_of`), and how far below the
#: limit [1, relative] a flight's actions must keep for its scaled copy to be the other's
#: least-effort flight (an active bound is within the solver's 1e-8 of the limit).
_SCALE_TOLERANCE = 1e-12
_OFF_LIMIT = 1e-6


def lead_and_follower(first: 'AxisProgram', second: 'AxisProgram'
                      ) -> tuple['AxisProgram', 'AxisProgram', float | None]:
    """``(lead, follower, r)``: where one of the two programs is the other scaled by ``r``
    (:meth:`AxisProgram.scale_of`), the larger one leads and ``r`` scales it to the
    follower; else ``(first, second, None)``."""
    r = first.scale_of(second)
    if r is not None:
        return first, second, r
    r = second.scale_of(first)
    return (second, first, r) if r is not None else (first, second, None)


class AxisProgram:
    """One axis: ``x_{k+1} = a_k x_k + b u_k``, with ``a_k = a + u_z,k da`` (the vertical
    action's share; zero for z itself), from ``x0``; ``amplitude`` [rad] bounds
    ``sqrt(eta^2 + (eta_dot / omega)^2)`` at every step (None: no bound, for z), ``limit``
    [m/s^2] every action."""

    def __init__(self, a: np.ndarray, da: np.ndarray, b: np.ndarray, x0: np.ndarray,
                 amplitude: float | None, limit: float, omega: float,
                 knot_steps: int = KNOT_STEPS) -> None:
        self.a, self.da, self.b, self.x0 = a, da, b, x0
        self.amplitude, self.limit, self.omega = amplitude, limit, omega
        self.knot_steps = knot_steps

    def scale_of(self, other: 'AxisProgram') -> float | None:
        """``r``, ``|r| <= 1``, where ``other`` is this program scaled by ``r``: the same
        model, limit and knots, its start ``r x0`` and its amplitude ``|r|`` times this
        one's (within :data:`_SCALE_TOLERANCE`), as for the two horizontal axes of a start
        whose horizontal state lies along one line (from rest anywhere, or on the diagonal);
        else None. ``-1`` is the mirror image.

        Why it pays: ``other``'s flights are then ``r`` times this one's under a limit
        ``1 / |r|`` times as wide. So it is feasible wherever this one is, its least
        amplitude over its share is at most this one's, and its least-effort flight is
        ``r`` times this one's wherever that keeps off the limit (:meth:`scaled_flight`):
        one cone program instead of two."""
        if other.amplitude is None or self.amplitude is None or not (
                self.limit == other.limit and self.omega == other.omega
                and self.knot_steps == other.knot_steps and np.array_equal(self.a, other.a)
                and np.array_equal(self.da, other.da) and np.array_equal(self.b, other.b)):
            return None
        norm2 = float(self.x0 @ self.x0)
        if norm2 == 0.0:
            same = not other.x0.any() and other.amplitude == self.amplitude
            return 1.0 if same else None
        # Clipped: two starts of one length give |r| = 1 to rounding, a mirror image or the same.
        r = min(max(float(other.x0 @ self.x0) / norm2, -1.0), 1.0)
        tolerance = _SCALE_TOLERANCE * math.sqrt(norm2)
        if np.max(np.abs(other.x0 - r * self.x0)) > tolerance or \
                abs(other.amplitude - abs(r) * self.amplitude) > \
                _SCALE_TOLERANCE * self.amplitude:
            return None
        return r

    def scaled_flight(self, r: float, flight: tuple[np.ndarray, np.ndarray]
                      ) -> tuple[np.ndarray, np.ndarray] | None:
        """The least-effort flight of the program this one scales by ``r``
        (:meth:`scale_of`), from this one's ``flight`` (actions, states) of as many steps:
        ``r`` times it, where that is the scaled program's own; None where it may not be
        (``0 < |r| < 1`` and an action of ``flight`` at the limit, which binds this program
        and not that one: solve it)."""
        actions, states = flight
        if 0.0 < abs(r) < 1.0 and np.max(np.abs(actions)) >= self.limit * (1.0 - _OFF_LIMIT):
            return None
        return r * actions, r * states

    def solve(self, steps: int, vertical: np.ndarray | None = None, knots_only: bool = False,
              also: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
        """Actions (steps,) and states (steps + 1, n) of the least-effort feasible flight
        under the vertical actions ``vertical`` (steps,) [m/s^2] (None: hover), or None
        where none is feasible.

        The amplitude is first asked only at the knots: where that is infeasible, so is
        asking it at every step. Where the solution swings beyond it between knots, those
        steps are asked too, and the program solved again, until no step does.
        ``knots_only``: stop after the first solve (the relaxation, feasible where
        :meth:`least_amplitude` is within the amplitude); its solution may swing beyond the
        amplitude between knots. ``also``: steps whose blocks are asked from the first solve
        on (another axis' :meth:`binding_steps`): the same flight, in fewer rounds where
        this axis binds there too."""
        program = self._program(steps, vertical)
        if self.amplitude is None:
            return program.solve(np.zeros(0, int))
        asked = program.knots[1:] - 1
        if knots_only:
            return program.solve(asked)
        if also is not None and len(also):
            asked = np.union1d(asked, program.block_steps(np.asarray(also)))
        for _ in range(_CUT_ROUNDS):
            solved = program.solve(asked)
            if solved is None:
                return None
            amplitude = np.hypot(solved[1][1:, 2], solved[1][1:, 3] / self.omega)
            beyond = amplitude > self.amplitude * (1.0 + _CUT_TOLERANCE)
            beyond[asked] = False
            if not beyond.any():
                return solved
            asked = np.union1d(asked, program.block_steps(np.flatnonzero(beyond)))
        return program.solve(np.arange(steps))

    def binding_steps(self, states: np.ndarray) -> np.ndarray:
        """The steps of a flight's ``states`` (steps + 1, n), the states after them, where
        its amplitude is within :data:`_BINDING` of this axis' bound (none without one)."""
        if self.amplitude is None:
            return np.zeros(0, int)
        amplitude = np.hypot(states[1:, 2], states[1:, 3] / self.omega)
        return np.flatnonzero(amplitude >= self.amplitude * (1.0 - _BINDING))

    def least_amplitude(self, steps: int, vertical: np.ndarray | None = None) -> float:
        """The least swing amplitude [rad] at the knots of any flight of ``steps`` steps to
        rest within the action limit, under the vertical actions ``vertical`` (None: hover);
        inf where none reaches rest. :meth:`solve` with ``knots_only`` is feasible where
        this is within :attr:`amplitude` (but for the solver's tolerance)."""
        program = self._program(steps, vertical)
        return program.least_amplitude(program.knots[1:] - 1)

    def _program(self, steps: int, vertical: np.ndarray | None) -> '_Program':
        """The program of ``steps`` steps under the vertical actions ``vertical`` (None:
        hover), which scale the pendulum's stiffness step by step."""
        uz = np.zeros(steps) if vertical is None else np.asarray(vertical, float)
        if uz.shape != (steps,):
            raise ValueError(f'{len(uz)} vertical actions for a program of {steps} steps')
        return _Program(self, steps, self.a[None] + uz[:, None, None] * self.da[None])


class _Program:
    """The cone program of one axis for ``steps`` steps under the per-step transition
    matrices ``a`` (steps, n, n): what every solve shares, whichever steps ask the
    amplitude."""

    def __init__(self, axis: AxisProgram, steps: int, a: np.ndarray) -> None:
        self.axis, self.steps, self.a = axis, steps, a
        n = self.n = len(axis.x0)
        shape = layout(steps, n, axis.knot_steps)
        self.knots, self.T, self.P = shape.knots, shape.T, shape.P
        self.P_least = shape.P_least
        self.nx, self.nu = shape.nx, shape.nu
        self.x_cols, self.u_cols, self.known = shape.x_cols, shape.u_cols, shape.known
        knots, blocks = self.knots, len(self.knots) - 1
        self.maps = _block_maps(knots, a, axis.b)
        rows, cols, vals = [], [], []
        ends = knots[1:] - 1  # the steps ending at a knot: x_{t_{j+1}} - map = 0
        for i in range(n):
            r, c, v = self._rows(n * np.arange(blocks) + i, self.maps[ends, i], ends)
            rows += r + [n * np.arange(blocks) + i]
            cols += c + [n * np.arange(blocks) + i]
            vals += v + [np.ones(blocks)]
        rows.append(self.nx + np.arange(n))  # the last knot's state is rest
        cols.append(self.nx - n + np.arange(n))
        vals.append(np.ones(n))
        r0 = self.nx + n  # the action bounds: u <= limit, -u <= limit
        rows += [r0 + np.arange(self.nu), r0 + self.nu + np.arange(self.nu)]
        cols += [self.nx + np.arange(self.nu)] * 2
        vals += [np.ones(self.nu), -np.ones(self.nu)]
        self.base = [np.concatenate(rows)], [np.concatenate(cols)], [np.concatenate(vals)]
        self.base_rhs = np.r_[self.maps[ends[0], :, :n] @ axis.x0, np.zeros(self.nx),
                              np.full(2 * self.nu, axis.limit)]
        self.cones = [clarabel.ZeroConeT(self.nx + n), clarabel.NonnegativeConeT(2 * self.nu)]

    def block_steps(self, steps: np.ndarray) -> np.ndarray:
        """Every step of the blocks that hold ``steps``."""
        block = np.unique(np.searchsorted(self.knots, steps, side='right') - 1)
        return np.concatenate([np.arange(self.knots[j], self.knots[j + 1]) for j in block])

    def _rows(self, rows: np.ndarray, coeff: np.ndarray, steps: np.ndarray):
        """Rows ``rows`` minus the maps' rows ``coeff`` (len(steps), n + 2) of ``steps``:
        triplets for the constraint matrix."""
        n, later = self.n, ~self.known[steps]
        return ([np.repeat(rows[later], n), np.repeat(rows, 2)],
                [self.x_cols[steps[later]].ravel(), self.u_cols[steps].ravel()],
                [-coeff[later, :n].ravel(), -coeff[:, n:].ravel()])

    def _problem(self, asked: np.ndarray, free_amplitude: bool = False):
        """The constraint matrix, its right-hand side and cones, with the amplitude asked at
        the steps ``asked`` (the states after them). ``free_amplitude``: the amplitude is a
        variable, the last column, instead of the axis' bound."""
        axis, n = self.axis, self.n
        columns = self.nx + self.nu + free_amplitude
        rows, cols, vals = (list(part) for part in self.base)
        rhs, cones = [self.base_rhs], list(self.cones)
        if len(asked):  # (amplitude, eta_k, eta_dot_k / omega) in the cone
            r1 = len(self.base_rhs) + 3 * np.arange(len(asked))
            first = self.known[asked]
            cone_rhs = np.zeros((len(asked), 3))
            if free_amplitude:
                rows, cols = rows + [r1], cols + [np.full(len(asked), columns - 1)]
                vals = vals + [-np.ones(len(asked))]
            else:
                cone_rhs[:, 0] = axis.amplitude
            for comp, scale in ((2, 1.0), (3, 1.0 / axis.omega)):
                coeff = scale * self.maps[asked, comp]
                r, c, v = self._rows(r1 + comp - 1, coeff, asked)
                rows, cols, vals = rows + r, cols + c, vals + v
                cone_rhs[first, comp - 1] = coeff[first, :n] @ axis.x0
            rhs.append(cone_rhs.ravel())
            cones += [clarabel.SecondOrderConeT(3)] * len(asked)
        b = np.concatenate(rhs)
        M = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(len(b), columns))
        return M, b, cones

    def solve(self, asked: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The solution with the amplitude asked at the steps ``asked`` (the states after
        them), or None where infeasible."""
        axis, n = self.axis, self.n
        M, b, cones = self._problem(asked)
        solution = _solved(self.P, np.zeros(self.nx + self.nu), M, b, cones)
        if solution is None:
            return None
        z = np.asarray(solution.x)
        knot_states = np.vstack([axis.x0, z[:self.nx].reshape(-1, n)])
        u = z[self.nx:]
        block = self.u_cols[:, 0] - self.nx
        inputs = np.c_[knot_states[block], u[block], u[block + 1]]  # (steps, n + 2)
        states = np.vstack([axis.x0, np.einsum('kij,kj->ki', self.maps, inputs)])
        return self.T @ u, states

    def least_amplitude(self, asked: np.ndarray) -> float:
        """The least amplitude [rad] at the steps ``asked`` of any flight to rest within the
        action limit (inf where none is)."""
        M, b, cones = self._problem(asked, free_amplitude=True)
        q = np.zeros(M.shape[1])
        q[-1] = 1.0
        solution = _solved(self.P_least, q, M, b, cones)
        return math.inf if solution is None else float(solution.x[-1])


def _solved(P, q, M, b, cones):
    """Clarabel's solution of ``min x'Px/2 + q'x`` s.t. ``b - Mx`` in ``cones``, or None
    where it did not solve."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solution = clarabel.DefaultSolver(P, q, M, b, cones, settings).solve()
    return solution if solution.status == clarabel.SolverStatus.Solved else None


def warm_up(longest: int = 0) -> None:
    """Compile the block maps (numba; cached on disk after the first time), so that a node's
    first plan does not wait for the compiler; and lay out the programs of every number of
    steps up to ``longest`` (z's two states and a horizontal axis' four), so that no plan
    does: a plan at new numbers of steps laid out about ten, 10-15 ms. The 1200 layouts of
    12 s at 50 Hz take 1.7 s and 31 MB (``docs/benchmarks.md``). The knots come from a
    program's own layout: they are read-only there, which numba compiles for apart."""
    _block_maps(layout(3, 2, 2).knots, np.tile(np.eye(2), (3, 1, 1)), np.ones(2))
    for steps in range(1, longest + 1):
        for n in (2, 4):
            layout(steps, n, KNOT_STEPS)


def _block_maps(knots: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Every step's state as an affine map of its block: ``maps[k]`` (n, n + 2) takes
    ``(x at the block's first knot, its action, the next knot's action)`` to the state after
    step ``k``, under the transitions ``a`` (steps, n, n) and the action column ``b`` (n,)."""
    return _block_maps_compiled(np.ascontiguousarray(knots, np.int64),
                                np.ascontiguousarray(a, float), np.ascontiguousarray(b, float))


@numba.njit(cache=True)
def _block_maps_compiled(knots, a, b):  # compiled: in numpy it was a tenth of a plan's cost
    n = b.shape[0]
    maps = np.zeros((knots[-1], n, n + 2))
    current = np.zeros((n, n + 2))
    for j in range(len(knots) - 1):
        length = knots[j + 1] - knots[j]
        current[:, :] = 0.0
        for i in range(n):
            current[i, i] = 1.0
        for q in range(length):
            k = knots[j] + q
            s = q / length
            current = a[k] @ current
            current[:, n] += (1.0 - s) * b
            current[:, n + 1] += s * b
            maps[k] = current
    return maps
