# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The paths the tail's realistic loops take (issue 14) give what the plain computations give.

The tail bench (``bipedplan bench --tail``) drives the planner with noisy states, a wrong ω,
a delay and a push, and a robot that does not move. The replans there take paths that an
ideal walk never does: faces of the footstep QP that no longer reach one of the boundedness
rows, touchdowns moved earlier at state after state. Each test runs such a loop with a
reusing planner and one that reuses nothing (``reuse=False``, the public switch) on the same
measured states and compares every plan, and checks that the path in question was taken.
"""

import numpy as np
import pytest

from bipedplan_ros import Planner
from bipedplan_ros.core.qp import active_set_qp, solve_box_qp
from bipedplan_ros.online import horizon_memo, parametric
from bipedplan_ros.online.policy import WalkPolicy
from bipedplan_ros.tools.bench.closed_loops import BipedplanMethod, GOAL, ROBOT_DT, ROBUST
from bipedplan_ros.tools.bench.settings import OMEGA, planner_params
from bipedplan_ros.tools.bench.tail import NOISE, SCENARIOS
from bipedplan_ros.tools.robot import Imperfections, LipRobot

SAMPLES = np.linspace(0.0, 2.0, 41)


def assert_same_plan(a, b, t):
    """Two plans of the same state agree (to solver tolerance)."""
    assert a.capturable == b.capturable
    assert len(a.footsteps) == len(b.footsteps)
    np.testing.assert_allclose(a.transition_times, b.transition_times, atol=1e-9, rtol=0)
    np.testing.assert_allclose(a.zmp_values, b.zmp_values, atol=1e-6, rtol=0)
    ea, eb = a.evaluate(t + SAMPLES), b.evaluate(t + SAMPLES)
    for key in ('com', 'com_velocity', 'dcm'):
        np.testing.assert_allclose(ea[key], eb[key], atol=1e-6, rtol=0)
    for fa, fb in zip(a.footsteps, b.footsteps):
        np.testing.assert_allclose(fa.position, fb.position, atol=1e-6, rtol=0)
        assert abs(fa.touchdown_time - fb.touchdown_time) < 1e-9 and fa.side == fb.side


def closed_loop(robot, duration, stuck=False, params=None, check=True, start=0.0):
    """A reusing and a cold planner on the same measured states of ``robot``, as the tail does.

    The reusing one drives the robot (and prepares touchdowns, as planner_node does); from
    ``start`` [s] on every plan is compared with the cold one's. ``stuck``: the measured state
    stays the first one. Returns both planners.
    """
    params = params or planner_params()
    hot, cold = Planner(params), Planner(params, reuse=False)
    first = robot.measure()
    for planner in (hot, cold):
        planner.replan(*first)
        planner.set_goal(*GOAL)
    robot.measure()                  # (as the bench's loop does: the same noise)
    for _ in range(int(round(duration / ROBOT_DT))):
        t, position, velocity = first if stuck else robot.measure()
        if stuck:
            t = robot.t
        a, b = hot.replan(t, position, velocity), cold.replan(t, position, velocity)
        if check and t >= start:
            assert_same_plan(a, b, t)
        hot.prepare(1.5 * ROBOT_DT)
        if stuck:
            robot.t += ROBOT_DT
        else:
            robot.step(a)
    assert not cold.reuse and cold.stats.fast_solves == 0
    return hot, cold


def combined_loop(duration):
    """The tail's combined loop (noise, ω 5 % off, a 10 ms delay, a push) as the bench runs it.

    bipedplan with the robustness estimator driving the robot for ``duration`` [s].
    """
    _, imperfect, pushes, _ = SCENARIOS[3]
    method = BipedplanMethod(imperfect.delay, references=True, prepare=True, **ROBUST)
    robot = LipRobot(OMEGA, ROBOT_DT, imperfect)
    method.start(*robot.measure())
    pending = sorted(pushes)
    for _ in range(int(round(duration / ROBOT_DT))):
        while pending and pending[0][0] <= robot.t + 1e-9:
            robot.push(pending.pop(0)[1])
        plan = method.command(*robot.measure())
        method.idle()
        robot.step(plan)


def test_faces_missing_a_row_are_solved_compiled(monkeypatch):
    """A face that reaches no variable of one boundedness row is solved by the compiled kernel.

    At the end of the noise loop's walk the plan closest to bounded holds every lateral
    variable at a limit: the primal active set from it meets a face whose KKT matrix has a zero
    row (numpy's least squares, before: ~4 ms with HiGHS). The kernel frees a variable that
    reaches the missed row, and finds solve_box_qp's minimiser; no replan goes to numpy.
    """
    with_rows, fallbacks = [], []
    kernel = parametric.active_set

    def watched(h, f, e, beta, lb, ub, x, work, max_iter):
        problem = (h, f, e.copy(), beta.copy(), lb, ub, x.copy(), work.copy())
        iterations = kernel(h, f, e, beta, lb, ub, x, work, max_iter)
        if e.shape[0]:
            with_rows.append((problem, iterations, x.copy()))
        return iterations

    def numpy_solve(*args):
        fallbacks.append(args)
        return solve_box_qp(*args)

    monkeypatch.setattr(parametric, 'active_set', watched)
    monkeypatch.setattr(parametric, 'solve_box_qp', numpy_solve)
    closed_loop(LipRobot(OMEGA, ROBOT_DT, Imperfections(**NOISE)), 6.5, start=5.8)
    assert not fallbacks
    degenerate = 0
    for (h, f, e, beta, lb, ub, x0, work0), iterations, x in with_rows:
        assert iterations > 0
        ref = solve_box_qp(h, f, e, beta, lb, ub)
        assert ref.feasible
        np.testing.assert_allclose(x, ref.a, atol=1e-9, rtol=0)
        assert np.abs(e @ x - beta).max() <= 1e-9
        # (numpy's active set from the same start cycles on such a face: it went to an LP)
        degenerate += not active_set_qp(h, f, e, beta, lb, ub, x0, work0).converged
    assert degenerate, 'the loop no longer meets a face missing a row'


@pytest.mark.parametrize('robot', ['noise', 'omega', 'combined', 'lag'], ids=str)
def test_realistic_loops_plan_like_cold_plans(robot):
    """Under the tail's noise, ω error, push and ZMP lag, reusing changes no plan (4 s).

    Every state compared. (The lag loop's planner is told the lag, ``zmp_lag``, and has the
    estimator, as the tail's bipedplan.)
    """
    params = None
    if robot == 'combined':
        imperfect = Imperfections(omega_ratio=1.05, **NOISE)
    elif robot == 'lag':
        imperfect = SCENARIOS[5][1]
        assert imperfect.lag > 0.0
        params = planner_params(zmp_lag=imperfect.lag, **ROBUST)
    else:
        imperfect = Imperfections(**NOISE) if robot == 'noise' else Imperfections(omega_ratio=1.05)
    hot, _ = closed_loop(LipRobot(OMEGA, ROBOT_DT, imperfect), 4.0, params=params)
    assert hot.stats.fast_solves > hot.stats.exact_solves


def test_stuck_robot_plans_like_cold_plans(monkeypatch):
    """A robot that does not move: touchdown after touchdown moved earlier, the same plans.

    Each move is a new walk revision, so a new horizon, whose QP (which does not depend on the
    times) the reusing planner takes from the horizon before instead of assembling it again:
    mostly the horizon in use with the new times (``retimed``), else a build on the same QP.
    """
    assembled = []
    assemble = horizon_memo.horizon_qp

    def counted(qp_in, qp_out):
        assembled.append(qp_in.prep_free)
        assemble(qp_in, qp_out)

    monkeypatch.setattr(horizon_memo, 'horizon_qp', counted)
    hot, cold = closed_loop(LipRobot(OMEGA, ROBOT_DT), 3.0, stuck=True)
    hot_assembled = len(assembled) - cold.stats.horizons_built   # (cold: every horizon built)
    made = hot.stats.horizons_built + hot.stats.retimed
    print(f'reusing planner: {hot.stats.horizons_built} horizons built, {hot.stats.retimed} '
          f'retimed, {hot_assembled} assembled')
    assert hot.stats.retimed > hot.stats.horizons_built
    assert hot_assembled < 0.5 * made


def test_a_new_omega_is_taken_and_its_horizon_built_between_states(monkeypatch):
    """With omega identified, the model changes in ``prepare`` (idle time), not in a replan.

    A robot whose ω is 15 % above the model's: the estimate climbs to it in the walk's first
    second, and the plans follow it in steps of 2 %. Each step is taken after a replan, with the
    horizon of the walk for the new model, which the next replan uses; the cold planner (never
    prepared) takes the same steps in its replans, and every plan is the same.
    """
    switches = []
    adapt, prepare = Planner._adapt, Planner.prepare
    where = ['replan']

    def watched_adapt(self, ratio):
        changed = adapt(self, ratio)
        if changed:
            switches.append((self.reuse, where[-1]))
        return changed

    def watched_prepare(self, within):
        where.append('prepare')
        try:
            return prepare(self, within)
        finally:
            where.pop()

    monkeypatch.setattr(Planner, '_adapt', watched_adapt)
    monkeypatch.setattr(Planner, 'prepare', watched_prepare)
    hot, cold = closed_loop(LipRobot(OMEGA, ROBOT_DT, Imperfections(omega_ratio=1.15)), 1.5,
                            params=planner_params(**ROBUST))
    in_hot = [w for reuse, w in switches if reuse]
    assert len(in_hot) >= 5 and set(in_hot) == {'prepare'}, switches
    assert [w for reuse, w in switches if not reuse] == ['replan'] * len(in_hot)
    assert hot.stats.prepared_used >= len(in_hot)


def test_a_walk_begun_again_off_its_goal_is_warmed_between_states(monkeypatch):
    """The noise loop's walk ends beyond its goal's tolerance and begins again (a goal retry).

    That walk's QP is assembled and solved in the ``prepare`` before (idle time, on a scratch
    walk begun from the predicted state); the replan that begins it finds the QP assembled;
    every plan is the cold planner's.
    """
    events = []
    who = [None, 'replan']
    replan, prepare = Planner.replan, Planner.prepare
    start_request, assemble = WalkPolicy._start_request, horizon_memo.horizon_qp

    def watched_replan(self, *args):
        who[0] = self.reuse
        events.append(('replan', self.reuse))
        return replan(self, *args)

    def watched_prepare(self, within):
        who[:] = [self.reuse, 'prepare']
        try:
            return prepare(self, within)
        finally:
            who[1] = 'replan'

    def watched_start(self, t, state, backup, goal_far):
        events.append(('retry' if goal_far else 'start', self.reuse))
        return start_request(self, t, state, backup, goal_far)

    def counted(qp_in, qp_out):
        events.append(('assembled', who[0], who[1]))
        assemble(qp_in, qp_out)

    monkeypatch.setattr(Planner, 'replan', watched_replan)
    monkeypatch.setattr(Planner, 'prepare', watched_prepare)
    monkeypatch.setattr(WalkPolicy, '_start_request', watched_start)
    monkeypatch.setattr(horizon_memo, 'horizon_qp', counted)
    hot, cold = closed_loop(LipRobot(OMEGA, ROBOT_DT, Imperfections(**NOISE)), 6.0,
                            params=planner_params(**ROBUST), start=5.0)
    assert hot.stats.warmed == 1 and cold.stats.warmed == 0
    retry = events.index(('retry', True))
    begun = max(k for k in range(retry) if events[k] == ('replan', True))
    end = next((k for k in range(retry, len(events)) if events[k][0] == 'replan'), len(events))
    assert ('assembled', True, 'prepare') in events[:begun]
    assert ('assembled', True, 'replan') not in events[begun:end]
    assert ('assembled', False, 'replan') in events[retry:]     # (the cold planner's)


@pytest.mark.parametrize('freeze', [0.0, 0.1], ids=['no freeze', 'freeze 0.1 s'])
def test_retimed_horizon_is_the_built_one(freeze):
    """A touchdown moved earlier: the horizon in use with the new times is the one built anew.

    (:func:`~bipedplan_ros.online.horizon.retimed`, which the solver makes instead of a build.)
    Everything the times make (times, timing, touchdowns) equals build_horizon's for the new walk
    revision; the rest is the same objects; the walk's footholds land at the new times.
    """
    from bipedplan_ros.online.horizon import build_horizon, retimed
    from bipedplan_ros.online.horizon_memo import TailArrays

    params = planner_params(foothold_freeze_time=freeze)
    planner = Planner(params)
    robot = LipRobot(OMEGA, ROBOT_DT)
    planner.replan(*robot.measure())
    planner.set_goal(*GOAL)
    checked = 0
    for k in range(900):
        t, position, velocity = robot.measure()
        robot.step(planner.replan(t, position, velocity))
        hz, walk = planner._solver.horizon_in_use, planner._walk
        if k % 60 or hz is None or not hz.free_idx:
            continue
        times, revision = [e.time for e in walk.entries], walk.revision
        shift = 0.004
        walk.shift_times(hz.first_free, shift)
        key = (params, *walk.key(t, params.foothold_freeze_time))
        if key[2:] == hz.key[2:]:
            window = planner.unit().d
            new = retimed(hz, key, shift, window)
            built = build_horizon(key, walk, planner.feet, params, window, TailArrays(), t)
            assert new.frozen_idx == built.frozen_idx and new.free_idx == built.free_idx
            np.testing.assert_array_equal(new.times, built.times)
            assert new.timing == built.timing
            for a, b in zip(new.tail, built.tail):
                np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
            for a, b in zip(new.feet_meta, built.feet_meta):
                np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
            for a, b in zip(new.outputs, built.outputs):
                np.testing.assert_array_equal(a, b)
            assert new.qp is hz.qp and new.key == key and hz.key != key
            assert all(e.foot.touchdown_time == e.time for e in walk.entries[hz.first_free:])
            checked += 1
        # (Put back: the planner goes on with the walk as it was.)
        for e, time in zip(walk.entries, times):
            if e.time != time:
                e.time, e._retimed = time, True
        walk.revision = revision
    assert checked >= 5


def test_standing_qp_prepared_ahead_is_the_one_solved():
    """StandingBalance.prepare builds the QP of the feet a walk will end on, before that.

    The solve on them then finds it made (the same object) and plans as a cold one; prepared
    again (or with the memo off) it does nothing.
    """
    from bipedplan_ros.core.footsteps import Footstep, LEFT, RIGHT
    from bipedplan_ros.fast.unit import UnitTransition
    from bipedplan_ros.online.standing import StandingBalance

    p = planner_params()
    unit = UnitTransition(0.1, p.omega)
    feet = {LEFT: Footstep(np.array([2.0, 0.1]), 0.0, LEFT, 1.0),
            RIGHT: Footstep(np.array([2.0 + 1e-9, -0.1]), 0.0, RIGHT, 1.5)}
    hot, cold = StandingBalance(), StandingBalance(enabled=False)
    assert hot.prepare(p, feet, unit) and not hot.prepare(p, feet, unit)
    assert not cold.prepare(p, feet, unit)
    made = hot._memo[1][0]
    x_u = np.array([2.03, -0.02])
    a, b = hot.solve(6.0, x_u, p, feet, unit), cold.solve(6.0, x_u, p, feet, unit)
    assert a.qp is made
    np.testing.assert_array_equal(a.result.a, b.result.a)
    np.testing.assert_array_equal(a.targets, b.targets)


def test_standing_weights_are_the_unit_transitions():
    """The standing QP's weights (1 - X, X), X = x_u*(-T), from the compiled kernel.

    (A new standing QP, at the end of every walk, made them by the unit's slower evaluation.)
    Solves of new feet then plan as the cold planner's (StandingBalance(enabled=False)).
    """
    from bipedplan_ros.core.footsteps import Footstep, LEFT, RIGHT
    from bipedplan_ros.fast.unit import UnitTransition
    from bipedplan_ros.online.standing import StandingBalance

    p = planner_params()
    for window in (0.0, 0.1):
        unit = UnitTransition(window, p.omega)
        big_x = float(unit.x_u_star(np.array([-p.step_duration]))[0])
        hot, cold = StandingBalance(), StandingBalance(enabled=False)
        rng = np.random.default_rng(3)
        for k in range(20):
            centre = rng.uniform(-1.0, 1.0, 2)
            feet = {LEFT: Footstep(centre + [0.0, 0.1], 0.0, LEFT, 0.0),
                    RIGHT: Footstep(centre - [0.0, 0.1], 0.0, RIGHT, 0.0)}
            x_u = centre + rng.normal(scale=0.02 if k % 4 else 0.3, size=2)
            hot.solve(0.0, x_u, p, feet, unit)
            a = hot.solve(0.0, x_u + 1e-4, p, feet, unit)          # (the kept problem)
            b = cold.solve(0.0, x_u + 1e-4, p, feet, unit)
            assert a.result.feasible == b.result.feasible and not b.fast
            np.testing.assert_allclose(a.result.a, b.result.a, atol=1e-9, rtol=0)
            np.testing.assert_allclose(a.targets, b.targets, atol=1e-9, rtol=0)
            # (side by side, heading +x: E = [(1 - X) I, X I], beta = x_u - mid)
            np.testing.assert_allclose(a.e_mat, np.hstack([(1 - big_x) * np.eye(2),
                                                           big_x * np.eye(2)]), atol=1e-15, rtol=0)
            mid = 0.5 * (feet[LEFT].position + feet[RIGHT].position)
            np.testing.assert_allclose(a.beta, x_u + 1e-4 - mid, atol=1e-12, rtol=0)


def test_compiled_timing_check_is_the_python_one(monkeypatch):
    """The replan's timing check in one compiled call decides as its Python steps do.

    (``fast.timing.timing_adaptation`` against ``online.timing.timing_adaptation_reference``:
    the bounds, the moving targets' weights, the room, the shift and whether it counts.) On every
    check of a noisy loop with ω 5 % off and of a stuck robot, where the first step keeps
    reaching the edges of its ranges and touchdowns move earlier.
    """
    from bipedplan_ros.online import solver, timing

    kernel, kinds = solver.timing_adaptation, {'clear': 0, 'kept': 0, 'shift': 0}

    def compared(*args):
        copies = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
        got = kernel(*args)
        want = timing.timing_adaptation_reference(*copies)
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), (got, want)
        lo_along, hi_along, lo_lateral, hi_lateral = args[-1][:4]
        a, feasible = args[2], args[1]
        clear = feasible and lo_along < a[0] < hi_along and lo_lateral < a[1] < hi_lateral
        kinds['clear' if clear else 'shift' if want > 0.0 else 'kept'] += 1
        return got

    monkeypatch.setattr(solver, '_timing_adaptation', compared)
    closed_loop(LipRobot(OMEGA, ROBOT_DT, Imperfections(omega_ratio=1.05, **NOISE)), 3.0,
                check=False)
    closed_loop(LipRobot(OMEGA, ROBOT_DT), 2.0, stuck=True, check=False)
    print(kinds)
    assert min(kinds.values()) >= 10, kinds


def test_limits_settled_in_the_replan_call_are_its_steps(monkeypatch):
    """A replan whose held limits changed settles them in one compiled call, as its steps do.

    (``fast.replan.replan_settle`` against ``settle_limits``, the factorisation of the limits
    found and ``replan_walk`` on them.) On every such replan of a noisy loop with ω 5 % off and a
    stuck robot: the same limits, status, check, scratch, rows and piece tables.
    """
    from bipedplan_ros.fast.qp import settle_limits
    from bipedplan_ros.fast.replan import replan_walk

    fused, counts = parametric.ParametricBoxQP.replan_settled, {'settled': 0, 'refused': 0}

    def compared(qp, t, state, horizon, walk, layout, out):
        start = None if qp.active is None else qp.active.copy()
        got = fused(qp, t, state, horizon, walk, layout, out)
        if start is None:
            assert got is None
            return got
        held = start.astype(np.int64)
        psi = out[0][:horizon[0].shape[0] + 1].copy()
        status = settle_limits(qp.h, qp.f, qp.bmat, qp.base, qp.lb, qp.ub, qp.limits, psi,
                               state[2], held, parametric.SETTLE_STEPS)
        fac = qp.factor(held) if status == 0 else None
        if got is None:
            counts['refused'] += 1
            assert fac is None or replan_walk(t, state, horizon, fac[3], walk,
                                              tuple(np.empty_like(o) for o in out))[0] == 1
            return got
        counts['settled'] += 1
        assert fac is not None
        np.testing.assert_array_equal(got[0].active, held)
        steps = tuple(np.empty_like(o) for o in out)
        status, clear = replan_walk(t, state, horizon, fac[3], walk, steps)
        assert (status, clear) == got[1:]
        for mine, theirs in zip(out, steps):
            np.testing.assert_allclose(mine, theirs, rtol=1e-9, atol=1e-12)
        return got

    monkeypatch.setattr(parametric.ParametricBoxQP, 'replan_settled', compared)
    closed_loop(LipRobot(OMEGA, ROBOT_DT, Imperfections(omega_ratio=1.05, **NOISE)), 3.0,
                check=False)
    closed_loop(LipRobot(OMEGA, ROBOT_DT), 2.0, stuck=True, check=False)
    print(counts)
    assert counts['settled'] >= 20, counts


def test_closest_plans_in_the_replan_call_are_the_exact_solvers(monkeypatch):
    """Where no plan is bounded (or was last), the replan's compiled call plans as ``exact`` does.

    (``fast.replan.replan_closest`` against ``ParametricBoxQP.exact`` from the same limits.) On
    every such replan around the push of the combined loop: the same plan closest to bounded, or
    where a plan is bounded again the same minimiser; the same limits held, verdict and ZMP rows;
    also where the replan skips the active-set steps its settle has just tried.
    """
    from bipedplan_ros.fast.pieces import affine_rows

    fused = parametric.ParametricBoxQP.replan_closest
    counts = {'closest': 0, 'bounded': 0, 'declined': 0, 'without the settle': 0}

    def compared(qp, t, state, horizon, walk, layout, out, settle=True):
        before = qp.active, qp.closest
        got = fused(qp, t, state, horizon, walk, layout, out, settle)
        counts['without the settle'] += not settle
        if before[0] is None and before[1] is None:
            assert got is None
            return got
        after = qp.active, qp.closest
        qp.active, qp.closest = before
        psi = out[0][:horizon[0].shape[0] + 1].copy()
        sol, _, _ = qp.exact(psi, state[2])
        qp.active, qp.closest = after
        if got is None:
            counts['declined'] += 1
            return got
        counts['bounded' if sol.feasible else 'closest'] += 1
        assert got[0].feasible == sol.feasible
        np.testing.assert_allclose(got[0].a, sol.a, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(got[0].active, sol.active)
        rows = np.empty_like(out[1])
        affine_rows(horizon[2], horizon[3], sol.a, rows)
        first_tail = walk[3]
        np.testing.assert_allclose(out[1][:first_tail], rows[:first_tail], rtol=0, atol=1e-9)
        return got

    monkeypatch.setattr(parametric.ParametricBoxQP, 'replan_closest', compared)
    combined_loop(3.0)
    print(counts)
    assert counts['closest'] >= 10 and counts['bounded'] >= 3, counts
    assert counts['without the settle'] >= 3, counts


def test_a_retimed_horizons_template_is_the_one_made_for_it(monkeypatch):
    """A touchdown moved earlier updates the horizon's plan template as plan_template makes it.

    (``solution.retimed_template``: the times and the first lift-off change, nothing else.) At
    every retime of a stuck robot's loop.
    """
    from bipedplan_ros.online import solver
    from bipedplan_ros.online.solution import plan_template

    retime, checked = solver.Solver._retime, []

    def compared(self, t, hz, walk, p, unit, shift):
        retime(self, t, hz, walk, p, unit, shift)
        new = self._horizon
        if new is not hz and new.layout is not None:
            got, want = new.layout.template, plan_template(new.times, unit, new, p.swing_height)
            assert got[1:] == want[1:]
            assert got[0].keys() == want[0].keys()
            for key, value in want[0].items():
                if isinstance(value, np.ndarray):
                    np.testing.assert_array_equal(got[0][key], value)
                else:
                    assert got[0][key] == value, key
            checked.append(t)

    monkeypatch.setattr(solver.Solver, '_retime', compared)
    closed_loop(LipRobot(OMEGA, ROBOT_DT), 3.0, stuck=True)
    assert len(checked) >= 10, checked


def test_a_delayed_plan_keeps_its_tables_only_where_the_state_is_on_them(monkeypatch):
    """With a control delay the plan of the measured state keeps the solved plan's piece tables.

    (``Plan.from_state``: where the measured state is on the trajectory the solve's tables
    describe, from the state predicted a delay later.) At every state of the combined loop (10 ms
    delay): the references the same as from tables made again for the measured state (to 1e-9),
    and tables made again where the ZMP before the plan's start differs (a transition done
    within the delay).
    """
    from bipedplan_ros.online.plan import Plan

    made, counts = Plan.from_state, {'kept': 0, 'made again': 0}
    samples = np.linspace(0.0, 0.04, 21)

    def compared(self, t0, position, velocity):
        out = made(self, t0, position, velocity)
        kept = out._pieces is not None and out._pieces is self._pieces
        counts['kept' if kept else 'made again'] += 1
        fresh = made(self, t0, position, velocity)
        fresh._pieces = None
        got, want = out.evaluate(t0 + samples), fresh.evaluate(t0 + samples)
        for key in ('zmp', 'com', 'com_velocity', 'dcm'):
            np.testing.assert_allclose(got[key], want[key], rtol=0, atol=1e-9)
        return out

    monkeypatch.setattr(Plan, 'from_state', compared)
    combined_loop(4.0)
    print(counts)
    assert counts['kept'] > 10 * counts['made again'] > 0, counts


def test_kernels_called_directly_get_their_exact_types(monkeypatch):
    """The kernels a replan calls past numba's dispatch (``fast._jit.direct``) get exact types.

    Past the dispatch a strided view or an int array would be misread, not refused: with the
    dispatchers back in their place (which refuse with a TypeError), the realistic loops (noise,
    ω off, a delay and a push; a stuck robot; the swing foot's acceleration limited) run
    through, and the direct entries are in use otherwise.
    """
    from bipedplan_ros.fast import COMPILED
    from bipedplan_ros.fast.estimator import estimator_update
    from bipedplan_ros.fast.replan import replan_closest, replan_settle, replan_walk
    from bipedplan_ros.fast.timing import timing_adaptation
    from bipedplan_ros.online import estimator, solver

    checked = {'_replan_walk': (parametric, replan_walk),
               '_replan_settle': (parametric, replan_settle),
               '_replan_closest': (parametric, replan_closest),
               '_estimator_update': (estimator, estimator_update),
               '_timing_adaptation': (solver, timing_adaptation)}
    calls = dict.fromkeys(checked, 0)
    for name, (module, dispatcher) in checked.items():
        if COMPILED:
            assert getattr(module, name) is not dispatcher, name

        def counted(*args, _dispatcher=dispatcher, _name=name):
            calls[_name] += 1
            return _dispatcher(*args)

        monkeypatch.setattr(module, name, counted)
    combined_loop(4.0)
    closed_loop(LipRobot(OMEGA, ROBOT_DT), 2.0, stuck=True, check=False)
    limited = planner_params().replace(swing_foot_acceleration=20.0)
    closed_loop(LipRobot(OMEGA, ROBOT_DT, Imperfections(**NOISE)), 2.0, params=limited,
                check=False)
    print(calls)
    assert min(calls.values()) > 0, calls
