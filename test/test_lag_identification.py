# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A robot whose ZMP lags its reference by a lag nobody told (issue 13).

With ``omega_estimation_time`` set and ``zmp_lag`` 0 the estimator identifies the lag together
with the natural frequency (:class:`~bipedplan_ros.online.estimator.LagFit`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bipedplan_ros import Planner, PlannerParams
from bipedplan_ros.online import estimator
from bipedplan_ros.online.estimator import LagFit, StateEstimator
from bipedplan_ros.tools.robot import Imperfections, LipRobot, walk

GOAL = (2.0, 0.0, 0.0)
ROBUST = {'state_filter_time': 0.03, 'omega_estimation_time': 1.0}
PUSH = [(1.3, (0.1, 0.05))]


def _walk(imperfections, duration=10.0, **params):
    """The pushed walk to GOAL; (result, planner, the lag in use at every state)."""
    params = PlannerParams(**params)
    robot = LipRobot(params.omega, 0.002, imperfections)
    planner = Planner(params)
    lags = []
    result = walk(planner, robot, GOAL, duration, pushes=PUSH,
                  on_replan=lambda cpu, plan: lags.append(planner.estimator.lag))
    return result, planner, np.array(lags)


def _at_rest_on_the_goal(result, tol=0.03):
    return (not result.diverged and np.linalg.norm(result.final_position - GOAL[:2]) < tol
            and result.final_speed < 0.01)


@pytest.mark.parametrize('lag', [0.03, 0.06])
def test_a_lag_not_told_is_identified_and_the_walk_ends_at_rest_on_the_goal(lag, monkeypatch):
    """A 30-60 ms lag, zmp_lag 0: identified within 10 % after 2 s, the walk ends on its goal.

    Pushed, it ends at rest within 3 cm; identifying omega alone (the lag taken as 0), the same
    walk diverges.
    """
    result, planner, lags = _walk(Imperfections(lag=lag), **ROBUST)
    assert _at_rest_on_the_goal(result)
    assert np.all(np.abs(lags[1000:] - lag) < 0.1 * lag)
    assert planner.estimator.ratio == pytest.approx(1.0, abs=0.01)
    monkeypatch.setattr(estimator, 'LAG_CANDIDATES', (0.0,))
    assert _walk(Imperfections(lag=lag), **ROBUST)[0].diverged


def test_a_lag_not_told_under_noise():
    """A 40 ms lag and 2 mm / 2 cm/s of noise: the lag within 40 % after 2 s, ends on the goal."""
    imp = Imperfections(lag=0.04, position_noise=0.002, velocity_noise=0.02, seed=1)
    result, _, lags = _walk(imp, duration=12.0, **ROBUST)
    assert _at_rest_on_the_goal(result)
    assert np.all(np.abs(lags[1000:] - 0.04) < 0.4 * 0.04)


def test_without_a_lag_the_identification_changes_nothing(monkeypatch):
    """On the ideal robot the lag identified stays 0: the walk is the one of omega alone.

    Every state of it, bit for bit, as with the lag taken as 0.
    """
    result, planner, lags = _walk(Imperfections(), **ROBUST)
    assert np.all(lags == 0.0)
    assert _at_rest_on_the_goal(result, 0.01)
    monkeypatch.setattr(estimator, 'LAG_CANDIDATES', (0.0,))
    alone, _, _ = _walk(Imperfections(), **ROBUST)
    np.testing.assert_array_equal(result.positions, alone.positions)


def test_a_told_lag_is_used_as_told():
    """zmp_lag > 0 is the only lag (only omega identified); without identification, no fit."""
    for compiled in (True, False):
        told = StateEstimator(PlannerParams(zmp_lag=0.05, **ROBUST), compiled=compiled)
        assert told.lags == (0.05,) and told.lag == 0.05
        assert StateEstimator(PlannerParams(zmp_lag=0.05), compiled=compiled).lags == ()
    assert StateEstimator(PlannerParams(zmp_lag=0.05, **ROBUST), compiled=False)._fit.lags == (
        0.05,)
    result, planner, lags = _walk(Imperfections(lag=0.05), zmp_lag=0.05, **ROBUST)
    assert np.all(lags == 0.05)
    assert _at_rest_on_the_goal(result, 0.01)


def _lateral_zmp(t):
    """[m] A lateral ZMP stepping by 0.2 m in 0.1 s (a cubic) every 0.5 s."""
    phase = min((t % 0.5) / 0.1, 1.0)
    side = 1.0 if int(t / 0.5) % 2 else -1.0
    return side * (0.1 - 0.2 * (1.0 - phase * phase * (3.0 - 2.0 * phase)))


def _fit_on_samples(lag, ratio, late=(0.0, 0.0), omega=3.5, dt=0.002, duration=4.0):
    """A LagFit fed the samples of an exact lagged LIP, the CoM swaying under the ZMP.

    Over ``late`` (from, to) [s] the robot applies the ZMP of 0.1 s before (a plan's ZMP
    committed but not applied). Returns the fit and the largest lag it used.
    """
    fit = LagFit(omega, 0.0, 1.0)
    applied = most = 0.0
    for k in range(int(round(duration / dt))):
        t = k * dt
        p = _lateral_zmp(t)
        command = _lateral_zmp(t - 0.1) if late[0] <= t < late[1] else p
        applied = command + (applied - command) * (math.exp(-dt / lag) if lag > 0.0 else 0.0)
        fit.applied(dt, 0.0, p, None)
        com = 0.05 * math.sin(2.0 * math.pi * (t - 0.05))
        fit.sample(dt, 0.0, com, 0.0, (ratio * omega) ** 2 * (com - applied) * dt)
        most = max(most, fit.lag)
    return fit, most


@pytest.mark.parametrize('lag, ratio', [(0.0, 0.9), (0.045, 1.1), (0.12, 1.0)])
def test_the_fit_recovers_lag_and_omega_from_exact_samples(lag, ratio):
    """Exact samples of a lagged LIP: the lag within 3 ms (between candidates too), omega 0.5 %."""
    fit, _ = _fit_on_samples(lag, ratio)
    assert fit.lag == pytest.approx(lag, abs=0.003)
    assert fit.ratio == pytest.approx(ratio, rel=0.005)


def test_a_brief_misfit_moves_the_lag_in_use_little(monkeypatch):
    """The ZMP of the first 0.2 s applied 0.1 s late, no lag: the lag used stays below 20 ms.

    Followed at once, with the model's omega counting as little as the lag's prior (0.02 s of
    walking, not OMEGA_PRIOR), the same samples put it at the largest candidate; it ends at 0.
    """
    fit, most = _fit_on_samples(0.0, 1.0, late=(0.0, 0.2))
    assert most < 0.02 and fit.lag == 0.0
    monkeypatch.setattr(estimator, 'LAG_RATE', math.inf)
    monkeypatch.setattr(estimator, 'OMEGA_PRIOR', estimator.PRIOR)
    assert _fit_on_samples(0.0, 1.0, late=(0.0, 0.2))[1] == estimator.LAG_CANDIDATES[-1]


class _Both:
    """The planner's (compiled) estimator, checked at every state against the Python one."""

    def __init__(self, compiled, params):
        self.compiled = compiled
        self.python = StateEstimator(params, compiled=False)
        self.states = 0

    def __getattr__(self, name):
        return getattr(self.compiled, name)

    def update(self, t, position, velocity, last, omega=None):
        got = self.compiled.update(t, position, velocity, last, omega)
        want = self.python.update(t, position, velocity, last, omega)
        for a, b in zip(got, want):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)
        assert (self.compiled.lag, self.compiled.ratio) == pytest.approx(
            (self.python.lag, self.python.ratio), rel=1e-12, abs=1e-15)
        assert self.compiled.applied_zmp == pytest.approx(self.python.applied_zmp, abs=1e-14)
        self.states += 1
        return got


@pytest.mark.skipif(not estimator.COMPILED, reason='numba is not there: only the Python runs')
@pytest.mark.parametrize('imperfections, params', [
    (Imperfections(lag=0.04, omega_ratio=1.05, position_noise=0.002, velocity_noise=0.02,
                   seed=3), ROBUST),
    (Imperfections(lag=0.03), dict(ROBUST, zmp_lag=0.03)),
    (Imperfections(position_noise=0.002, velocity_noise=0.02, seed=4),
     {'state_filter_time': 0.03}),
    (Imperfections(lag=0.02, delay=0.01), {'zmp_lag': 0.02, 'control_delay': 0.01}),
])
def test_the_compiled_estimator_is_the_python_one(imperfections, params):
    """Every state of a pushed walk (noise, lag, ω off, delay): the kernel estimates as the Python.

    The equivalent state, the lag and ratio in use and the applied ZMP, to 1e-12, given the
    same measured states and plans (the planner runs on the kernel's).
    """
    params = PlannerParams(**params)
    robot = LipRobot(params.omega, 0.002, imperfections)
    planner = Planner(params)
    both = planner._estimator = _Both(planner.estimator, params)
    walk(planner, robot, GOAL, 4.0, pushes=PUSH)
    assert both.states > 1900
    assert planner.estimator.compiled._arrays is not None


@pytest.mark.parametrize('compiled', [True, False], ids=['compiled', 'python'])
def test_a_state_held_still_tells_nothing_of_omega(compiled):
    """A measured state that does not change while the plan walks 1 s: the estimate stays.

    (A frozen estimator, a robot held still.) The same state with 1e-9 m of noise is a
    pendulum that does not follow its ZMP, and the estimate falls to its floor.
    """
    if compiled and not estimator.COMPILED:
        pytest.skip('numba is not there: only the Python runs')
    rng = np.random.default_rng(5)
    for jitter, settles_at in ((0.0, 1.0), (1e-9, estimator.RATIO_RANGE[0])):
        params = PlannerParams(**ROBUST)
        planner = Planner(params)
        planner._estimator = StateEstimator(params, compiled=compiled)
        planner.replan(0.0, np.zeros(2), np.zeros(2))
        planner.set_goal(*GOAL)
        for k in range(1, 500):
            planner.replan(0.002 * k, jitter * rng.normal(size=2), np.zeros(2))
        assert planner.estimator.ratio == pytest.approx(settles_at, abs=0.02), jitter
