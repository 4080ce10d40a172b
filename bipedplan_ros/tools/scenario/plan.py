# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Solving a scenario: the one-step timing (13), or :math:`C\alpha = b` over free lengths.

:func:`plan_scenario` builds the ZMP family of the scenario's steps (the fixed ones in the
offset; with a swing leg, the equivalent ZMP (23)), its rows, solves them with
:func:`~bipedplan_ros.core.design.solve_design`, and returns a :class:`ScenarioPlan`: the
ZMP, the CoM from the actual initial state, and samples of both for JSON and figures.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from .spec import Scenario
from ...core.basis import cubic_basis, PiecewisePolynomial, step_basis
from ...core.constants import MAX_POSITION
from ...core.design import (boundedness_row, Constraint, DesignResult, final_position_row,
                            final_velocity_row, solve_design, stack, StepTiming,
                            total_distance_row, variable_step_time, ZmpFamily)
from ...core.lip import LipTrajectory
from ...core.swing import (equivalent_zmp_family, SwingMotion, total_zmp_along, TwoMassModel,
                           walking_swing)
from ...exceptions import BipedplanError, DesignError, InvalidInput, ScenarioError

_Swing = tuple[SwingMotion, TwoMassModel] | None   # the swing leg's motion and masses


@dataclass(frozen=True)
class ScenarioPlan:
    r"""A solved scenario.

    Attributes:
        scenario: The input.
        alpha: All step lengths [m], designed and fixed.
        step_times: All step times :math:`t_i` [s] (a free time already moved).
        zmp: Desired (total) ZMP [m].
        driving_zmp: The ZMP the CoM is planned for: ``zmp``, or the equivalent ZMP (23).
        com: The CoM motion from the actual initial state.
        capturable: Whether the design absorbed the initial state.
        ratio: :math:`\rho` of (15) for a free time, else None.
        result: The :class:`~bipedplan_ros.core.design.DesignResult` (None without free lengths).
        C, b, constraint_names: The solved system (None without free lengths).
        swing: The swing motion and its mass model, or None.
        notes: What the solver did that the scenario did not ask for (a step not taken, a
            null-space choice replaced within the bounds), one sentence each.
    """

    scenario: Scenario
    alpha: np.ndarray
    step_times: np.ndarray
    zmp: PiecewisePolynomial
    driving_zmp: PiecewisePolynomial
    com: LipTrajectory
    capturable: bool
    ratio: float | None
    result: DesignResult | None
    C: np.ndarray | None
    b: np.ndarray | None
    constraint_names: tuple[str, ...]
    swing: _Swing = None
    notes: tuple[str, ...] = ()

    @property
    def residual(self) -> float:
        r""":math:`\|C\alpha - b\|`, or the boundedness error for a fixed/timed ZMP [m]."""
        if self.result is not None:
            return self.result.residual
        return abs(self.com.boundedness_error)

    def sample_times(self) -> np.ndarray:
        """The scenario's output times: ``duration`` after ``t0`` every ``sample_period`` [s]."""
        s = self.scenario
        count = int(round(s.duration / s.sample_period)) + 1
        return s.t0 + np.arange(count) * s.sample_period

    def sample(self) -> dict[str, Any]:
        """Sampled trajectories and the design figures, as plain lists (JSON-ready).

        Raises:
            ScenarioError: a value is not finite (a diverging CoM overflows when sampled
                too long), naming ``output.duration`` and the time it overflows.
        """
        with np.errstate(over='ignore', invalid='ignore'):
            out = self._sample()
        _require_finite(out, self.scenario)
        return out

    def _sample(self) -> dict[str, Any]:
        """:meth:`sample` without the check that every value is finite."""
        s = self.scenario
        t = self.sample_times()
        out: dict[str, Any] = {
            'name': s.name,
            'description': s.description,
            'omega': self.com.omega,
            'com_height': s.com_height,
            'gravity': s.gravity,
            'basis': s.basis,
            'initial_state': {'time': s.t0, 'position': s.position,
                              'velocity': _velocity(s, self.com)},
            'alpha': self.alpha.tolist(),
            'step_times': self.step_times.tolist(),
            'free': [step.free for step in s.steps],
            'footholds': (s.initial_zmp + np.cumsum(self.alpha)).tolist(),
            'capturable': self.capturable,
            'ratio': self.ratio,
            'residual': self.residual,
            'boundedness_error': self.com.boundedness_error,
            'matched_velocity': _matched_velocity(self.com),
            'constraints': list(self.constraint_names),
        }
        if self.result is not None and self.C is not None and self.b is not None:
            out.update(rank=self.result.rank, nullspace_dim=self.result.nullspace_dim,
                       method=self.result.method, C=self.C.tolist(), b=self.b.tolist())
        out.update(t=t.tolist(), zmp=self.zmp(t).tolist(), com=self.com.com(t).tolist(),
                   com_velocity=self.com.com_velocity(t).tolist(),
                   dcm=self.com.x_u(t).tolist())
        if self.swing is not None and s.swing is not None:
            extra = swing_report(self, t)
            out.update({key: np.asarray(value).tolist() for key, value in extra.items()})
            out['swing_terms'] = list(s.swing.terms)
            out['mass_ratio'] = self.swing[1].ratio
        return out


def _require_finite(out: dict[str, Any], s: Scenario) -> None:
    r"""ScenarioError if a sampled or reported value of ``out`` is NaN or infinite.

    JSON has no NaN or infinity; a CoM that diverges as :math:`e^{\omega t}` overflows
    after about :math:`709/\omega` s, so the message says from which sample on.
    """
    times = np.asarray(out['t'])
    for key, value in out.items():
        if _finite(value):
            continue
        if isinstance(value, list) and len(value) == len(times):
            first = float(times[[_finite(x) for x in value].index(False)])
            raise ScenarioError(
                f'output.duration: {s.duration:g} s is too long for this plan: {key} '
                f'overflows from t = {first:.6g} s (the CoM diverges as exp(omega t)); '
                f'sample at most {first - s.t0 - s.sample_period:.6g} s')
        raise ScenarioError(f'the plan of {s.name!r} has a non-finite {key}: {value!r}')


def _finite(value: Any) -> bool:
    """Whether every float in ``value`` (a number, or nested lists and dicts) is finite."""
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, (list, tuple)):
        return all(_finite(x) for x in value)
    if isinstance(value, dict):
        return all(_finite(x) for x in value.values())
    return True


def _velocity(s: Scenario, com: LipTrajectory) -> float:
    """The initial velocity: the scenario's, or for 'bounded' the matched one [m/s]."""
    return s.velocity if s.velocity is not None else _matched_velocity(com)


def _matched_velocity(com: LipTrajectory) -> float:
    """Initial velocity that satisfies (4) from the actual position [m/s]."""
    x0 = 0.5 * (com.x_u0 + com.x_s0)
    return com.omega * (com.x_u_star0 - x0)


def swing_report(plan: ScenarioPlan, t: np.ndarray) -> dict[str, np.ndarray]:
    """Swing quantities at times ``t`` [s], each [m].

    The equivalent ZMP, the swing foot, and the total ZMP of the two-mass model (21) with
    and without compensation, with its error.
    """
    if plan.swing is None:
        raise InvalidInput(f'scenario {plan.scenario.name!r} has no swing leg')
    motion, model = plan.swing
    s = plan.scenario
    x_swg = motion.x.zmp(plan.alpha)
    desired = plan.zmp(t)
    body = plan.com
    achieved = total_zmp_along(t, body, x_swg, motion.z, model)
    # Without compensation the body is planned for the desired total ZMP itself.
    plain = LipTrajectory(body.omega, plan.zmp, s.t0, s.position, _velocity(s, body))
    uncompensated = total_zmp_along(t, plain, x_swg, motion.z, model)
    return {
        'equivalent_zmp': plan.driving_zmp(t),
        'swing_x': x_swg(t),
        'swing_z': motion.z(t),
        'total_zmp_model': achieved,
        'total_zmp_error': achieved - desired,
        'total_zmp_error_max': np.max(np.abs(achieved - desired)),
        'uncompensated_error': uncompensated - desired,
        'uncompensated_error_max': np.max(np.abs(uncompensated - desired)),
    }


def _velocity_or_nan(s: Scenario) -> float:
    """The actual initial velocity; NaN for 'bounded' (only allowed with all steps fixed)."""
    return math.nan if s.velocity is None else s.velocity


def _step_bases(s: Scenario) -> list[PiecewisePolynomial]:
    """One unit basis per step: the Heaviside step, or the cubic over the step's window."""
    if s.basis == 'step':
        return [step_basis(step.time) for step in s.steps]
    windows = [step.window or (step.time, step.time) for step in s.steps]
    return [cubic_basis(a, b) for a, b in windows]


def plan_scenario(s: Scenario) -> ScenarioPlan:
    r"""Solve a scenario: the one-step timing (13), or :math:`C\alpha = b` over free lengths.

    Raises:
        DesignError: singular/inconsistent constraints, infeasible bounds, or a state that a
            free step time cannot absorb (the message carries the reason and :math:`\rho`).
    """
    try:
        return _plan(s)
    except BipedplanError:
        raise
    except (ValueError, ArithmeticError) as exc:  # pragma: no cover - defensive
        raise DesignError(f'scenario {s.name!r} could not be solved: {exc}', math.nan) from exc


def _plan(s: Scenario) -> ScenarioPlan:
    """:func:`plan_scenario` without its error translation."""
    bases = _step_bases(s)
    times = np.array([step.time for step in s.steps])
    # A free length has no value yet (0 until designed); a free time keeps its length.
    lengths = [0.0 if step.length is None else step.length for step in s.steps]
    if s.free_time is not None:
        return _plan_free_time(s, s.free_time, bases, times, lengths)
    total, driving, swing = _families(s, bases, times, lengths)
    if not s.free_lengths:
        return _plan_fixed(s, times, lengths, total, driving, swing)
    return _plan_free_lengths(s, times, lengths, total, driving, swing)


def _plan_free_time(s: Scenario, i_time: int, bases: list[PiecewisePolynomial],
                    times: np.ndarray, lengths: list[float]) -> ScenarioPlan:
    """Step ``i_time`` moved in time as (13) asks, or DesignError with the reason (15)."""
    others = PiecewisePolynomial.constant(s.initial_zmp)
    for i, (u, a) in enumerate(zip(bases, lengths)):
        if i != i_time:
            others = others + u * a
    latest = None
    if i_time + 1 < len(bases):
        u = bases[i_time]
        latest = float(bases[i_time + 1].breaks[0] - (u.breaks[-1] - u.breaks[0]))
    velocity = _velocity_or_nan(s)
    timing: StepTiming = variable_step_time(bases[i_time], lengths[i_time], s.omega,
                                            s.position, velocity, s.t0, others, latest)
    if not timing.capturable:
        raise DesignError(f'not capturable by moving step {i_time} in time: '
                          f'{timing.reason}', residual=math.nan,
                          details={'ratio': timing.ratio})
    if timing.basis is None:        # nothing to capture: the step is not taken
        lengths = [0.0 if i == i_time else a for i, a in enumerate(lengths)]
        com = LipTrajectory(s.omega, others, s.t0, s.position, velocity)
        return ScenarioPlan(s, np.array(lengths, float), times, others, others, com, True,
                            timing.ratio, None, None, None, ('boundedness',),
                            notes=(f'step {i_time} is not taken (alpha = 0): {timing.reason}',))
    bases[i_time] = timing.basis
    times[i_time] += timing.delay or 0.0
    zmp = others + timing.basis * lengths[i_time]
    com = LipTrajectory(s.omega, zmp, s.t0, s.position, velocity)
    return ScenarioPlan(s, np.array(lengths, float), times, zmp, zmp, com, True,
                        timing.ratio, None, None, None, ('boundedness',))


def _families(s: Scenario, bases: list[PiecewisePolynomial], times: np.ndarray,
              lengths: list[float]) -> tuple[ZmpFamily, ZmpFamily, _Swing]:
    """The desired ZMP over the free lengths (fixed steps in the offset).

    The ZMP the CoM is driven by (with a swing leg the equivalent ZMP (23)), and the swing leg.
    """
    free = s.free_lengths
    offset = PiecewisePolynomial.constant(s.initial_zmp)
    for i in range(len(bases)):
        if i not in free:
            offset = offset + bases[i] * lengths[i]
    total = ZmpFamily(offset, tuple(bases[i] for i in free))
    if s.swing is None:
        return total, total, None
    all_steps = ZmpFamily.from_bases(bases, s.initial_zmp)
    motion = walking_swing(times.tolist(), s.t0, s.swing.end_time, s.swing.apex, s.initial_zmp,
                           s.swing.height_profile)
    model = TwoMassModel(s.swing.body_mass, s.swing.swing_mass, s.gravity)
    eq_all = equivalent_zmp_family(all_steps, motion.x, motion.z, model, s.swing.terms)
    # The lengths that are not free go into the offset.
    return total, _restrict(eq_all, free, lengths), (motion, model)


def _plan_fixed(s: Scenario, times: np.ndarray, lengths: list[float], total: ZmpFamily,
                driving: ZmpFamily, swing: _Swing) -> ScenarioPlan:
    """Every step fixed: the CoM from the state (or, for 'bounded', the matched one)."""
    omega = s.omega
    velocity = _velocity_or_nan(s)
    if s.velocity is None:
        velocity = omega * (float(driving.offset.x_u_star(s.t0, omega)) - s.position)
    com = LipTrajectory(omega, driving.offset, s.t0, s.position, velocity)
    bounded = abs(com.boundedness_error) <= 1e-9
    return ScenarioPlan(s, np.array(lengths, float), times, total.offset, driving.offset,
                        com, bounded, None, None, None, None, (), swing)


def _rows(s: Scenario, total: ZmpFamily, driving: ZmpFamily) -> list[Constraint]:
    r"""The scenario's constraints as rows of :math:`C\alpha = b`."""
    omega, velocity = s.omega, _velocity_or_nan(s)
    rows: list[Constraint] = []
    for kind, spec in s.constraints:
        if kind == 'boundedness':
            rows.append(boundedness_row(driving, omega, s.t0, s.position, velocity))
        elif kind == 'final_velocity':
            rows.append(final_velocity_row(driving, omega, s.t0, s.position, velocity,
                                           spec['time'], spec['value']))
        elif kind == 'final_position':
            rows.append(final_position_row(driving, omega, s.t0, s.position, velocity,
                                           spec['time'], spec['value']))
        else:
            rows.append(total_distance_row(total, spec['value']))
    return rows


def _solve_options(s: Scenario) -> dict[str, Any]:
    """:func:`~bipedplan_ros.core.design.solve_design`'s keywords: null space and bounds."""
    options: dict[str, Any] = {}
    if 'k' in s.nullspace:
        options['k'] = s.nullspace['k']
    if 'v' in s.nullspace:
        options['v'] = s.nullspace['v']
    if 'cost' in s.nullspace:
        options.update(s.nullspace['cost'])
    lower = [s.steps[i].bounds[0] for i in s.free_lengths]
    upper = [s.steps[i].bounds[1] for i in s.free_lengths]
    if any(math.isfinite(x) for x in lower + upper):
        options.update(lower=lower, upper=upper)
    return options


def _plan_free_lengths(s: Scenario, times: np.ndarray, lengths: list[float],
                       total: ZmpFamily, driving: ZmpFamily, swing: _Swing) -> ScenarioPlan:
    r""":math:`C\alpha = b` over the free lengths, solved; the CoM from the actual state."""
    rows = _rows(s, total, driving)
    C, b = stack(rows)
    try:
        result = solve_design(C, b, **_solve_options(s))
    except InvalidInput as exc:
        raise ScenarioError(f'nullspace: {exc}') from None
    too_long = np.flatnonzero(np.abs(result.alpha) > MAX_POSITION)
    if too_long.size:
        i = s.free_lengths[int(too_long[0])]
        raise DesignError(f'steps[{i}]: the designed length {result.alpha[too_long[0]]:.3g} m '
                          f'is absurd (beyond {MAX_POSITION:g} m): the free step has almost no '
                          f'effect on the constraints ({s.steps[i].time - s.t0:g} s after t0)',
                          residual=result.residual, alpha=result.alpha)
    alpha = np.array([0.0 if a is None else a for a in lengths], float)
    alpha[s.free_lengths] = result.alpha
    zmp = total.zmp(result.alpha)
    drive = driving.zmp(result.alpha)
    com = LipTrajectory(s.omega, drive, s.t0, s.position, _velocity_or_nan(s))
    return ScenarioPlan(s, alpha, times, zmp, drive, com, True, None, result, C, b,
                        tuple(r.name for r in rows), swing, _bounded_notes(s, result))


def _bounded_notes(s: Scenario, result: DesignResult) -> tuple[str, ...]:
    """A note when the bounds replaced the design the null space asked for, else ()."""
    asked = result.unbounded
    if asked is None or np.allclose(asked, result.alpha, rtol=0.0, atol=1e-9):
        return ()
    held = [f'steps[{s.free_lengths[i]}] at its lower bound' for i in result.active_lower]
    held += [f'steps[{s.free_lengths[i]}] at its upper bound' for i in result.active_upper]
    if 'cost' in s.nullspace:
        what = (f'the cost minimiser alpha = {_metres(asked)} is outside the bounds: used the '
                'minimiser within them,')
    else:
        choice = next((f'nullspace.{key} = {s.nullspace[key]}' for key in ('k', 'v')
                       if key in s.nullspace), 'the minimum-norm design')
        what = (f'{choice} gives alpha = {_metres(asked)}, outside the bounds: replaced by '
                'the nearest feasible design')
    return (f'{what} alpha = {_metres(result.alpha)} (method: bounded'
            + (f'; {", ".join(held)})' if held else ')'),)


def _metres(values: np.ndarray) -> str:
    """Step lengths as ``[0.1000, -0.2000] m``."""
    return '[' + ', '.join(f'{a:.4f}' for a in values) + '] m'


def _restrict(family: ZmpFamily, free: list[int], lengths: list[float]) -> ZmpFamily:
    """Fix the parameters not in ``free`` to their ``lengths`` (into the offset)."""
    offset = family.offset
    for i, u in enumerate(family.bases):
        if i not in free:
            offset = offset + u * lengths[i]
    return ZmpFamily(offset, tuple(family.bases[i] for i in free))
