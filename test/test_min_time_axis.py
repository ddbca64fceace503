"""One axis' cone program of the minimum-time approach: its grid of knots, the piecewise
linear actions on it, the amplitude asked between knots where the knots alone let it break,
and the mirror image of a program."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.planning.min_time import AXES, Linearization, _solve_all
from swingfree_core.planning.min_time_axis import (
    JERK_WEIGHT,
    AxisProgram,
    _Program,
    interpolation,
    knot_layout,
)

OMEGA = math.sqrt(9.81 / 0.62)
LIMIT = 2.7


def axis(start, amplitude_deg, knot_steps=10, model=None, which=0):
    lin = Linearization.of(model or PaperModel())
    idx, u = AXES[which]
    sel = np.ix_(list(idx), list(idx))
    x0 = np.zeros(len(idx))
    x0[:len(start)] = start
    amplitude = None if amplitude_deg is None else math.radians(amplitude_deg)
    return AxisProgram(lin.A[sel], lin.dA[sel], lin.B[list(idx), u], x0, amplitude, LIMIT,
                       OMEGA, knot_steps)


def amplitude(states):
    return np.hypot(states[:, 2], states[:, 3] / OMEGA)


@pytest.mark.parametrize('steps', [1, 7, 10, 11, 99, 100, 437])
@pytest.mark.parametrize('knot_steps', [1, 5, 10])
def test_knots_are_laid_from_the_end_with_the_short_block_first(steps, knot_steps):
    knots = knot_layout(steps, knot_steps)
    gaps = np.diff(knots)
    assert knots[0] == 0 and knots[-1] == steps
    assert np.all(gaps[1:] == knot_steps) and 1 <= gaps[0] <= knot_steps


@pytest.mark.parametrize('steps, knot_steps', [(23, 5), (40, 10), (9, 1)])
def test_actions_are_linear_between_knots(steps, knot_steps):
    knots = knot_layout(steps, knot_steps)
    values = np.random.default_rng(steps).normal(size=len(knots))
    actions = interpolation(knots) @ values
    np.testing.assert_allclose(actions[knots[:-1]], values[:-1])
    expected = np.interp(np.arange(steps), knots, values)
    np.testing.assert_allclose(actions, expected, atol=1e-12)


@pytest.mark.parametrize('model', [PaperModel(), PendulumModel()], ids=['paper', 'pendulum'])
@pytest.mark.parametrize('start, amplitude_deg, steps, breaks', [
    ((-2.0,), 5.0, 185, True), ((-2.0,), 8.0, 155, True), ((1.3, 0.4), 6.0, 175, True),
    ((-20.0,), 7.0, 445, True), ((0.5, -0.6, 0.03, 0.05), 6.0, 80, False)])
def test_the_amplitude_holds_at_every_step_not_only_at_the_knots(model, start, amplitude_deg,
                                                                 steps, breaks):
    """Where the knots alone let the amplitude break between them (``breaks``), the steps
    between are asked too."""
    program = axis(start, amplitude_deg, model=model)
    solved = program.solve(steps)
    assert solved is not None
    actions, states = solved
    assert np.max(amplitude(states[1:])) <= math.radians(amplitude_deg) * (1 + 1e-5)
    np.testing.assert_allclose(states[-1], 0.0, atol=1e-6)
    assert np.max(np.abs(actions)) <= LIMIT + 1e-6
    knots = _Program(program, steps, np.broadcast_to(program.a, (steps, 4, 4)))
    _, loose = knots.solve(knots.knots[1:] - 1)
    assert (np.max(amplitude(loose[1:])) > math.radians(amplitude_deg) * (1 + 1e-3)) == breaks


def test_knots_cost_a_little_time_and_effort():
    """Piecewise linear actions are a restriction of free ones: from (-2, 0) under 8 deg at
    least as many steps, but no more than a few (2 measured), and never a lower cost (effort
    plus the jerk weight's share)."""
    free, knots = axis((-2.0,), 8.0, knot_steps=1), axis((-2.0,), 8.0)

    def least(program):
        return next(n for n in range(100, 200) if program.solve(n) is not None)

    n = least(free)
    assert n <= least(knots) <= n + 3
    def cost(actions):
        return np.sum(actions ** 2) + JERK_WEIGHT * np.sum(np.diff(np.r_[0, actions, 0]) ** 2)

    costs = [cost(p.solve(n + 5)[0]) for p in (free, knots)]
    assert costs[0] <= costs[1] * (1 + 1e-6)


def test_infeasible_when_too_short_or_the_budget_too_small():
    assert axis((-2.0,), 8.0).solve(60) is None
    assert axis((-20.0,), 2.0).solve(300) is None
    assert axis((0.0, 0.0, math.radians(5.0)), 4.0).solve(200) is None  # starts beyond it


@pytest.mark.parametrize('model', [PaperModel(), PendulumModel()], ids=['paper', 'pendulum'])
@pytest.mark.parametrize('start, amplitude_deg', [((-2.0,), 8.0), ((1.3, 0.4), 6.0),
                                                  ((0.5, -0.2, 0.03, -0.05), 10.0),
                                                  ((6.0, 1.0), 12.0)])
def test_the_least_amplitude_decides_the_relaxation(model, start, amplitude_deg):
    """Around the least number of steps, the knots-only program is feasible exactly where
    the least amplitude is within the bound; a flight asked for just that much is feasible,
    and its amplitude at the knots is no smaller."""
    program = axis(start, amplitude_deg, model=model)
    bound = math.radians(amplitude_deg)
    least = [program.least_amplitude(n) for n in range(40, 400, 6)]
    first = next(i for i, value in enumerate(least) if value <= bound)
    for n in range(40 + 6 * first - 12, 40 + 6 * first + 13, 2):
        value = program.least_amplitude(n)
        feasible = program.solve(n, knots_only=True) is not None
        if value == math.inf:  # beyond the action limit's reach
            assert not feasible
            continue
        if abs(value - bound) > 1e-6 * bound:
            assert feasible == (value < bound), (n, value, bound)
        tight = axis(start, math.degrees(value) * (1 + 1e-6), model=model)
        solved = tight.solve(n, knots_only=True)
        assert solved is not None
        knots = knot_layout(n)[1:]
        assert np.max(amplitude(solved[1][knots])) >= value * (1 - 1e-4)


def test_the_least_amplitude_is_infinite_where_no_flight_reaches_rest():
    # From 2 m away at most 2.7 m/s^2 needs 2 sqrt(2 / 2.7) s = 86 steps, bang-bang.
    assert axis((-2.0,), 8.0).least_amplitude(86) == math.inf
    assert axis((-2.0,), 8.0).least_amplitude(150) < math.inf
    # Under a vertical flight too: z's actions change the pendulum, not the reach.
    z = axis((1.0,), None, which=2).solve(150)
    assert axis((-2.0,), 8.0).least_amplitude(150, z[0]) < math.inf


def test_a_mirror_image_is_recognized_and_its_solution_is_the_negation():
    x, y = axis((-2.0, 0.3), 8.0), axis((-2.0, 0.3), 8.0, which=1)
    assert x.mirror_of(y) == 1.0
    assert x.mirror_of(axis((2.0, -0.3), 8.0, which=1)) == -1.0
    assert x.mirror_of(axis((-2.0, 0.3), 7.0, which=1)) is None
    assert x.mirror_of(axis((-2.0, 0.2), 8.0, which=1)) is None
    assert x.mirror_of(axis((-2.0, 0.3), 8.0, knot_steps=5, which=1)) is None
    mirrored = axis((2.0, -0.3), 8.0, which=1)
    a_x, s_x = x.solve(150)
    a_m, s_m = mirrored.solve(150)
    np.testing.assert_allclose(a_m, -a_x, atol=1e-4)  # the solver's tolerance
    np.testing.assert_allclose(s_m, -s_x, atol=1e-4)
    # Under a vertical flight too (it changes both axes' pendulum alike).
    z = axis((1.0,), None, which=2)
    flights = _solve_all([x, mirrored, z], 150)
    direct = mirrored.solve(150, flights[2][0])
    np.testing.assert_array_equal(flights[1][0], -flights[0][0])
    np.testing.assert_allclose(flights[1][0], direct[0], atol=1e-4)
    assert not np.allclose(direct[0], a_m, atol=1e-3)


@pytest.mark.parametrize('x_start, y_start, amplitude_deg, steps, fewer', [
    ((-4.6,), (-4.9,), 6.0, 283, True), ((-2.0, 0.3), (-1.6, -0.2), 8.0, 160, False),
    ((-20.0,), (-17.0,), 10.0, 420, True), ((3.0,), (-2.5, 0.4), 5.0, 220, False)])
def test_asking_another_axis_binding_blocks_first_gives_the_same_flight(
        x_start, y_start, amplitude_deg, steps, fewer, monkeypatch):
    """y's cut rounds may start from the blocks where x binds: the same least-effort flight
    (asking more of the bound where it holds changes nothing), in fewer solves where y binds
    where x does; and blocks where y does not bind change nothing either."""
    x, y = axis(x_start, amplitude_deg), axis(y_start, amplitude_deg, which=1)
    _, x_states = x.solve(steps)
    binding = x.binding_steps(x_states)
    assert len(binding) > 0
    assert np.all(amplitude(x_states[1:][binding]) >= math.radians(amplitude_deg) * 0.999)
    solves = []
    original = _Program.solve
    monkeypatch.setattr(_Program, 'solve', lambda self, asked: solves.append(len(asked))
                        or original(self, asked))
    plain = y.solve(steps)
    plain_solves = len(solves)
    solves.clear()
    seeded = y.solve(steps, also=binding)
    assert plain is not None and seeded is not None
    np.testing.assert_allclose(seeded[0], plain[0], atol=1e-3)  # the solver's tolerance
    assert np.max(amplitude(seeded[1][1:])) <= math.radians(amplitude_deg) * (1 + 1e-5)
    assert len(solves) < plain_solves if fewer else len(solves) <= plain_solves
    # Steps far from any binding stretch (the last ones, at rest) change nothing.
    idle = y.solve(steps, also=np.arange(steps - 3, steps))
    np.testing.assert_allclose(idle[0], plain[0], atol=1e-3)


def test_an_axis_without_a_bound_has_no_binding_steps():
    z = axis((1.0,), None, which=2)
    assert len(z.binding_steps(z.solve(150)[1])) == 0


def test_the_warm_up_compiles_what_a_plan_calls(python):
    """In a process of its own (this one may have compiled more already): after
    ``warm_up`` a program's solve compiles nothing more, so a node's first plan does not
    wait for the compiler."""
    import subprocess
    code = ('import numpy as np\n'
            'from swingfree_core.dynamics.models import PaperModel\n'
            'from swingfree_core.planning.min_time import AXES, Linearization\n'
            'from swingfree_core.planning import min_time_axis as m\n'
            'm.warm_up()\n'
            'compiled = len(m._block_maps_compiled.signatures)\n'
            'lin = Linearization.of(PaperModel())\n'
            '(idx, u) = AXES[0]\n'
            'sel = np.ix_(list(idx), list(idx))\n'
            'axis = m.AxisProgram(lin.A[sel], lin.dA[sel], lin.B[list(idx), u],\n'
            '                     np.array([-1.0, 0.0, 0.0, 0.0]), 0.2, 3.0, 4.0)\n'
            'assert axis.solve(120) is not None\n'
            'print(compiled, len(m._block_maps_compiled.signatures))\n')
    out = subprocess.run([python, '-c', code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['1', '1']
