"""One axis' cone program of the minimum-time approach: its grid of knots, the piecewise
linear actions on it, the amplitude asked between knots where the knots alone let it break,
and a program that is another's mirror image or scaled copy (one program for both)."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning import min_time, min_time_search
from swingfree_core.planning.min_time import AXES, Linearization, _solve_all, min_time_reference
from swingfree_core.planning.min_time_axis import (
    AxisProgram,
    _Program,
    lead_and_follower,
    warm_up,
)
from swingfree_core.planning.min_time_layout import (
    JERK_WEIGHT,
    TIE_BREAK,
    interpolation,
    knot_layout,
    layout,
)
from swingfree_core.planning.min_time_search import RelaxationExcess
from swingfree_core.planning.settle import ACTION_SHARE, TerminalSettle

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
    assert x.scale_of(y) == 1.0
    assert x.scale_of(axis((2.0, -0.3), 8.0, which=1)) == -1.0
    assert x.scale_of(axis((-2.0, 0.3), 7.0, which=1)) is None
    assert x.scale_of(axis((-2.0, 0.2), 8.0, which=1)) is None
    assert x.scale_of(axis((-2.0, 0.3), 8.0, knot_steps=5, which=1)) is None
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


def test_a_scaled_copy_is_recognized_only_where_start_and_amplitude_scale_alike():
    lead = axis((-4.9, 0.4, 0.01, -0.02), 7.0)
    r = 3.2 / 4.9
    follower = axis(tuple(r * np.array([-4.9, 0.4, 0.01, -0.02])), 7.0 * r, which=1)
    assert lead.scale_of(follower) == pytest.approx(r, rel=1e-14)
    assert follower.scale_of(lead) is None  # it would scale up: the larger one leads
    assert lead_and_follower(follower, lead) == (lead, follower, lead.scale_of(follower))
    flipped = axis(tuple(-r * np.array([-4.9, 0.4, 0.01, -0.02])), 7.0 * r, which=1)
    assert lead.scale_of(flipped) == pytest.approx(-r, rel=1e-14)
    assert lead.scale_of(axis((0.0,), 0.0, which=1)) == 0.0  # at the goal, no share
    longer = np.nextafter(lead.x0, 2.0 * lead.x0)  # one rounding further out: the same
    assert lead.scale_of(axis(tuple(longer), 7.0, which=1)) == 1.0
    for other in (axis((-3.2, 0.4 * r), 7.0 * r, which=1),  # not along the same line
                  axis((-3.2,), 7.0, which=1),  # an amplitude that does not scale
                  axis((-3.2,), 7.0 * r, knot_steps=5, which=1),
                  axis((-3.2,), 7.0 * r, model=PendulumModel(), which=1),
                  axis((-3.2,), None, which=1)):
        assert lead.scale_of(other) is None
        assert lead_and_follower(lead, other) == (lead, other, None)


@pytest.mark.parametrize('steps, vertical', [(270, None), (300, (1.0,)), (280, (-0.8,))])
def test_the_scaled_copy_of_a_flight_is_the_other_axis_least_effort_flight(steps, vertical):
    """Off the limit the follower's own solution is the lead's scaled, so one program stands
    for both; the vertical flight changes both axes' pendulum alike."""
    lead, r = axis((-4.9, 0.3), 6.0), 0.6
    follower = axis((-4.9 * r, 0.3 * r), 6.0 * r, which=1)
    z = None if vertical is None else axis(vertical, None, which=2).solve(steps)[0]
    led = lead.solve(steps, z)
    assert np.max(np.abs(led[0])) < LIMIT * 0.99
    scaled = lead.scaled_flight(r, led)
    own = follower.solve(steps, z)
    np.testing.assert_allclose(scaled[0], own[0], atol=1e-5)  # the solver's tolerance
    np.testing.assert_allclose(scaled[1], own[1], atol=1e-5)
    assert np.max(amplitude(scaled[1])) <= math.radians(6.0 * r) * (1 + 1e-5)
    axes = [lead, follower] + ([] if z is None else [axis(vertical, None, which=2)])
    if z is not None:
        flights = _solve_all(axes, steps)
        np.testing.assert_allclose(flights[1][0], r * flights[0][0], rtol=1e-14)
        np.testing.assert_array_equal(_solve_all(axes[1::-1] + axes[2:], steps)[0][0],
                                      flights[1][0])  # whichever comes first


def test_where_the_lead_is_held_by_the_limit_the_follower_is_solved_itself():
    """At the least steps from 2 m under 15 deg the lead's actions ride the 2.7 m/s^2 limit;
    its half-scaled copy has twice the room, so its own flight is another one."""
    lead, follower = axis((-2.0,), 15.0), axis((-1.0,), 7.5, which=1)
    z = axis((0.0,), None, which=2)
    led = lead.solve(120)
    assert np.max(np.abs(led[0])) == pytest.approx(LIMIT, abs=1e-6)
    assert lead.scaled_flight(0.5, led) is None
    own = follower.solve(120)
    assert not np.allclose(own[0], 0.5 * led[0], atol=1e-3)
    flights = _solve_all([lead, follower, z], 120)
    np.testing.assert_allclose(flights[1][0], own[0], atol=1e-6)
    # A step or two longer, it keeps off the limit and the copy is the follower's flight.
    longer = lead.solve(123)
    assert np.max(np.abs(longer[0])) < LIMIT * (1 - 1e-4)
    np.testing.assert_allclose(lead.scaled_flight(0.5, longer)[0], follower.solve(123)[0],
                               atol=1e-5)
    # The mirror image and the axis at rest need no such check: the same limit, or none.
    assert lead.scaled_flight(-1.0, led)[0] is not None
    np.testing.assert_array_equal(lead.scaled_flight(0.0, led)[0], np.zeros(120))


@pytest.mark.parametrize('steps', [140, 175, 260])
def test_the_search_solves_only_the_lead_of_a_scaled_pair_and_sees_the_same_excess(
        steps, monkeypatch):
    lead, follower = axis((-4.6,), 6.0 * 4.6 / 6.72), axis((-4.9,), 6.0 * 4.9 / 6.72, which=1)
    axes = [lead, follower, axis((1.5,), None, which=2)]
    z = axes[2].solve(steps)[0]
    separate = max(a.least_amplitude(steps, z) / a.amplitude - 1.0 for a in axes[:2])
    solved = []
    original = AxisProgram.least_amplitude
    monkeypatch.setattr(AxisProgram, 'least_amplitude',
                        lambda self, *args: solved.append(self) or original(self, *args))
    excess = RelaxationExcess(axes)(steps)
    assert solved == [follower]  # the larger start leads
    assert excess == pytest.approx(separate, abs=1e-6)


@pytest.mark.parametrize('planning_model', ['paper', 'pendulum'])
@pytest.mark.parametrize('start, budget', [
    ((4.6, 4.9, 4.8), 6.0), ((-3.0, 1.0, 2.0), 10.0), ((2.5, 0.0, -1.0), 8.0),
    ((-1.2, -4.0, 0.5), 15.0), ((0.3, 0.2, 3.0), 6.0)])
def test_from_rest_off_the_diagonal_the_reference_is_the_one_of_two_programs(
        planning_model, start, budget, monkeypatch):
    """The whole reference, with one program for both horizontal axes and with two: the
    same length and the same flight (to the solver's tolerance); moving along the same
    line counts too."""
    model = make_planning_model(planning_model)
    gains = TerminalSettle(1.2, min_time_s=12.0).min_time_response(model).gains
    lin = Linearization.of(model)
    x0 = make_state(start)
    x0[3:5] = 0.1 * x0[0:2]  # moving away from the goal, along the line
    references = []
    for scaled in (True, False):
        if not scaled:
            def two_programs(first, second):
                lead, follower, r = lead_and_follower(first, second)
                return (lead, follower, r) if r is not None and abs(r) == 1.0 \
                    else (first, second, None)
            monkeypatch.setattr(min_time, 'lead_and_follower', two_programs)
            monkeypatch.setattr(min_time_search, 'lead_and_follower', two_programs)
        references.append(min_time_reference(x0, math.radians(budget), model, lin, gains,
                                              ACTION_SHARE * 3.0))
    one, two = references
    assert one is not None and one.steps == two.steps
    np.testing.assert_allclose(one.actions, two.actions, atol=1e-4)
    np.testing.assert_allclose(one.states, two.states, atol=1e-4)


@pytest.mark.parametrize('steps', [1, 2, 9, 10, 11, 37, 100, 283, 601])
@pytest.mark.parametrize('knot_steps', [1, 3, 10])
def test_the_objective_is_effort_and_jerk_of_the_interpolated_actions(steps, knot_steps):
    """The banded objective against its definition: the upper triangle of ``T' F T`` over
    the knot actions (``F``: effort plus the squared change of each step's action, from and
    back to zero), nothing on the knot states; and the least-amplitude program's, a tie-break
    of it with the amplitude free."""
    shape = layout(steps, 4, knot_steps)
    T = interpolation(shape.knots).toarray()
    w = JERK_WEIGHT
    F = (1 + 2 * w) * np.eye(steps) - w * (np.eye(steps, k=1) + np.eye(steps, k=-1))
    expected = np.zeros((shape.nx + shape.nu,) * 2)
    expected[shape.nx:, shape.nx:] = np.triu(T.T @ F @ T)
    np.testing.assert_allclose(shape.P.toarray(), expected, rtol=1e-13, atol=1e-11)
    least = shape.P_least.toarray()
    assert least.shape == (shape.nx + shape.nu + 1,) * 2 and not least[-1].any()
    np.testing.assert_allclose(least[:-1, :-1], TIE_BREAK * expected, rtol=1e-13, atol=1e-23)
    assert shape.P.has_sorted_indices and shape.P.nnz <= 3 * shape.nu


def test_after_the_warm_up_no_plan_lays_out_a_program():
    layout.cache_clear()
    warm_up(130)
    misses = layout.cache_info().misses
    z = axis((1.0,), None, which=2).solve(120)
    assert axis((-1.0, 0.2), 8.0).solve(120, z[0]) is not None
    z = axis((1.0,), None, which=2).solve(127)
    assert axis((-1.0, 0.2), 8.0).least_amplitude(127, z[0]) < math.inf
    with pytest.raises(ValueError, match='127 vertical actions for a program of 120 steps'):
        axis((-1.0, 0.2), 8.0).least_amplitude(120, z[0])
    assert layout.cache_info().misses == misses == 260 + 1  # and the warm-up's own (3, 2, 2)
