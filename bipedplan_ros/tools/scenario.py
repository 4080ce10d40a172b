# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Scenario files: the paper's design problem as YAML, validated, and solved.

A scenario is a mapping with these keys (units in brackets; ``config/scenarios/README.md``
has the same text with examples)::

    name: fig3_variable_length     # optional, default: the file name without .yaml
    description: free text         # optional
    model:                         # exactly one of com_height or omega
      com_height: 0.30             # [m] z_c > 0, omega = sqrt(gravity / com_height)
      gravity: 9.81                # [m/s^2] > 0, default 9.81
      omega: 5.7                   # [1/s] > 0, instead of com_height
    basis:
      kind: cubic                  # 'step' (Heaviside, point feet) or 'cubic' (Fig. 1)
      double_support: 0.2          # [s] cubic only: width of the window in which the ZMP
                                   # moves, centred in each step interval; default 0
    initial_state:
      time: 0.0                    # [s] t0, default 0
      position: 0.05               # [m] actual CoM position x_c(t0)
      velocity: 0.1                # [m/s] actual CoM velocity, or 'bounded': the velocity
                                   # that satisfies (4) for the (fixed) ZMP
    initial_zmp: 0.0               # [m] foothold under the ZMP before the first step
    steps:                         # step i spans [t_{i-1}, t_i], t_0 = initial_state.time
      - time: 0.4                  # [s] t_i, strictly increasing, > t0
        length: 0.3                # [m] alpha_i; when free: ignored (length) or fixed (time)
        free: length               # 'length', 'time' or absent (fixed)
        window: [0.1, 0.3]         # [s] cubic only: explicit window, inside [t_{i-1}, t_i]
        bounds: [-0.4, 0.4]        # [m] free length only: lower and upper bound on alpha_i
    constraints:                   # rows of C alpha = b, default [boundedness]
      - boundedness                # (4)/(17) from the actual initial state
      - final_velocity: {time: 1.2, value: 0.0}   # [s], [m/s]
      - final_position: {time: 1.2, value: 0.6}   # [s], [m]
      - total_distance: 0.6                       # [m] final ZMP position L
    nullspace:                     # spare degrees of freedom: at most one of
      k: 0.5                       # kernel coordinates of IV-B (a number or a list)
      v: [0.0, 0.0]                # the vector v of (20), one entry per free step
      cost:                        # minimise ||W (alpha - reference)||^2
        weights: [1.0, 1.0]        # positive, per free step (default 1)
        reference: [0.3, 0.3]      # [m] per free step (default 0)
    swing:                         # optional: swing-leg compensation (21)-(24), point feet
      body_mass: 54.0              # [kg] M > 0
      swing_mass: 6.0              # [kg] m >= 0
      apex: 0.05                   # [m] swing height
      height_profile: linear       # 'linear' (z'' = 0, IV-C) or 'bump' (z'' kept)
      end_time: 1.0                # [s] the foot comes to rest above the last foothold
      terms: [x_swing, x_swing_acceleration, z_swing_acceleration]  # kept terms of (23)
    output:
      duration: 2.0                # [s] sampled span after t0, default 2
      sample_period: 0.01          # [s] default 0.01

With a free *time* only that one step is free and the only constraint is boundedness
((13), (15) and III-A.2). A free time moves the whole basis of its step (footnote 2).
With free lengths the fixed steps go into the offset :math:`p_0` and the design is
:math:`C\\alpha = b` over the free lengths. :func:`load_scenario` raises
:class:`~bipedplan_ros.exceptions.ScenarioError` naming the bad key and value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..core.basis import PiecewisePolynomial, cubic_basis, step_basis
from ..core.design import (Constraint, DesignResult, StepTiming, ZmpFamily, boundedness_row,
                     final_position_row, final_velocity_row, solve_design, stack,
                     total_distance_row, variable_step_time)
from ..exceptions import BipedplanError, DesignError, InvalidInput, ScenarioError
from ..core.lip import GRAVITY, LipTrajectory
from ..core.swing import (HEIGHT_PROFILES, SWING_TERMS, SwingMotion, TwoMassModel,
                    equivalent_zmp_family, total_zmp_along, walking_swing)

_TOP_KEYS = ('name', 'description', 'model', 'basis', 'initial_state', 'initial_zmp', 'steps',
             'constraints', 'nullspace', 'swing', 'output')
_CONSTRAINTS = ('boundedness', 'final_velocity', 'final_position', 'total_distance')


# ------------------------------------------------------------------------ the spec types
@dataclass(frozen=True)
class StepSpec:
    """One step of a scenario.

    Attributes:
        time: End :math:`t_i` of the step interval [s].
        length: :math:`\\alpha_i` [m] (None for a free length).
        free: ``'length'``, ``'time'`` or None.
        window: The cubic double-support window [s], or None.
        bounds: (lower, upper) on a free length [m].
    """

    time: float
    length: float | None
    free: str | None = None
    window: tuple[float, float] | None = None
    bounds: tuple[float, float] = (-math.inf, math.inf)


@dataclass(frozen=True)
class SwingSpec:
    """The swing leg of a scenario (see :func:`~bipedplan_ros.core.swing.walking_swing`)."""

    body_mass: float
    swing_mass: float
    apex: float
    height_profile: str
    end_time: float
    terms: tuple[str, ...]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; see the module docstring for the meaning of every field."""

    name: str
    description: str
    omega: float
    com_height: float
    gravity: float
    basis: str
    double_support: float
    t0: float
    position: float
    velocity: float | None          # None: 'bounded'
    initial_zmp: float
    steps: tuple[StepSpec, ...]
    constraints: tuple[tuple[str, dict], ...]
    nullspace: dict = field(default_factory=dict)
    swing: SwingSpec | None = None
    duration: float = 2.0
    sample_period: float = 0.01

    @property
    def free_lengths(self) -> list[int]:
        """Indices of the steps whose length is designed."""
        return [i for i, s in enumerate(self.steps) if s.free == 'length']

    @property
    def free_time(self) -> int | None:
        """Index of the step whose time is designed, or None."""
        free = [i for i, s in enumerate(self.steps) if s.free == 'time']
        return free[0] if free else None


# -------------------------------------------------------------------------- validation
def _fail(where: str, message: str) -> ScenarioError:
    return ScenarioError(f'{where}: {message}')


def _mapping(where: str, value: Any, allowed: tuple[str, ...]) -> Mapping[str, Any]:
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise _fail(where, f'must be a mapping, got {value!r}')
    for key in value:
        if key not in allowed:
            raise _fail(f'{where}.{key}' if where else str(key),
                        f'unknown key (allowed: {", ".join(allowed)})')
    return value


def _number(where: str, value: Any, *, positive: bool = False,
            nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(where, f'must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value):
        raise _fail(where, f'must be finite, got {value!r}')
    if positive and value <= 0.0:
        raise _fail(where, f'must be > 0, got {value!r}')
    if nonnegative and value < 0.0:
        raise _fail(where, f'must be >= 0, got {value!r}')
    return value


def _numbers(where: str, value: Any, size: int | None = None) -> list[float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise _fail(where, f'must be a number or a list of numbers, got {value!r}')
    out = [_number(f'{where}[{i}]', x) for i, x in enumerate(value)]
    if size is not None and len(out) != size:
        raise _fail(where, f'must have {size} entries (one per free step), got {len(out)}')
    return out


def parse_scenario(data: Any, name: str = 'scenario') -> Scenario:
    """Validate a scenario mapping (as loaded from YAML) and return a :class:`Scenario`.

    Raises:
        ScenarioError: the first bad key or value, named by its path (``steps[1].time``).
    """
    top = _mapping('', data, _TOP_KEYS)
    if not top:
        raise ScenarioError('the scenario is empty')
    name = str(top.get('name', name))
    description = str(top.get('description', ''))

    model = _mapping('model', top.get('model'), ('com_height', 'gravity', 'omega'))
    gravity = _number('model.gravity', model.get('gravity', GRAVITY), positive=True)
    if ('com_height' in model) == ('omega' in model):
        raise _fail('model', 'give exactly one of com_height or omega')
    if 'omega' in model:
        omega = _number('model.omega', model['omega'], positive=True)
        com_height = gravity / omega**2
    else:
        com_height = _number('model.com_height', model['com_height'], positive=True)
        omega = math.sqrt(gravity / com_height)

    basis = _mapping('basis', top.get('basis'), ('kind', 'double_support'))
    kind = basis.get('kind', 'step')
    if kind not in ('step', 'cubic'):
        raise _fail('basis.kind', f"must be 'step' or 'cubic', got {kind!r}")
    double_support = _number('basis.double_support', basis.get('double_support', 0.0),
                             nonnegative=True)

    state = _mapping('initial_state', top.get('initial_state'),
                     ('time', 'position', 'velocity'))
    t0 = _number('initial_state.time', state.get('time', 0.0))
    if 'position' not in state:
        raise _fail('initial_state.position', 'is required')
    position = _number('initial_state.position', state['position'])
    raw_velocity = state.get('velocity', 0.0)
    velocity = None if raw_velocity == 'bounded' else _number('initial_state.velocity',
                                                                raw_velocity)
    initial_zmp = _number('initial_zmp', top.get('initial_zmp', 0.0))

    steps = _parse_steps(top.get('steps'), t0, kind, double_support)
    constraints = _parse_constraints(top.get('constraints', ['boundedness']), t0)
    nullspace = _parse_nullspace(top.get('nullspace'))
    output = _mapping('output', top.get('output'), ('duration', 'sample_period'))
    duration = _number('output.duration', output.get('duration', 2.0), positive=True)
    period = _number('output.sample_period', output.get('sample_period', 0.01), positive=True)
    if duration / period > 200000:
        raise _fail('output.sample_period', f'{period} gives more than 200000 samples')

    scenario = Scenario(name, description, omega, com_height, gravity, kind, double_support,
                        t0, position, velocity, initial_zmp, steps, constraints, nullspace,
                        None, duration, period)
    swing = _parse_swing(top.get('swing'), scenario)
    scenario = Scenario(**{**scenario.__dict__, 'swing': swing})
    _check_design(scenario)
    return scenario


def _parse_steps(raw: Any, t0: float, kind: str, double_support: float) -> tuple:
    if not isinstance(raw, list) or not raw:
        raise _fail('steps', f'must be a non-empty list, got {raw!r}')
    steps = []
    previous = t0
    for i, item in enumerate(raw):
        where = f'steps[{i}]'
        item = _mapping(where, item, ('time', 'length', 'free', 'window', 'bounds'))
        if 'time' not in item:
            raise _fail(f'{where}.time', 'is required')
        time = _number(f'{where}.time', item['time'])
        if time <= previous:
            raise _fail(f'{where}.time', f'{time} must be greater than the previous time '
                        f'{previous} (step times strictly increasing after the initial time)')
        free = item.get('free')
        if free not in (None, 'length', 'time'):
            raise _fail(f'{where}.free', f"must be 'length' or 'time', got {free!r}")
        length = None
        if 'length' in item:
            length = _number(f'{where}.length', item['length'])
        elif free != 'length':
            raise _fail(f'{where}.length', 'is required for a step whose length is not free')
        window = None
        if 'window' in item:
            if kind != 'cubic':
                raise _fail(f'{where}.window', "only a 'cubic' basis has a window")
            w = _numbers(f'{where}.window', item['window'], 2)
            window = (w[0], w[1])
        elif kind == 'cubic':
            mid = 0.5 * (previous + time)
            if double_support > time - previous:
                raise _fail('basis.double_support', f'{double_support} s does not fit in '
                            f'step {i} ([{previous}, {time}])')
            window = (mid - 0.5 * double_support, mid + 0.5 * double_support)
        if window is not None:
            try:
                cubic_basis(window[0], window[1], previous, time)
            except InvalidInput as exc:
                raise _fail(f'{where}.window', f'{list(window)}: {exc}') from None
        bounds = (-math.inf, math.inf)
        if 'bounds' in item:
            if free != 'length':
                raise _fail(f'{where}.bounds', 'bounds apply to a free length only')
            b = item['bounds']
            if not isinstance(b, (list, tuple)) or len(b) != 2:
                raise _fail(f'{where}.bounds', f'must be [lower, upper], got {b!r}')
            lo = -math.inf if b[0] is None else _number(f'{where}.bounds[0]', b[0])
            hi = math.inf if b[1] is None else _number(f'{where}.bounds[1]', b[1])
            if lo > hi:
                raise _fail(f'{where}.bounds', f'lower {lo} exceeds upper {hi}')
            bounds = (lo, hi)
        steps.append(StepSpec(time, length, free, window, bounds))
        previous = time
    return tuple(steps)


def _parse_constraints(raw: Any, t0: float) -> tuple:
    if not isinstance(raw, list) or not raw:
        raise _fail('constraints', f'must be a non-empty list, got {raw!r}')
    out: list[tuple[str, dict]] = []
    for i, item in enumerate(raw):
        where = f'constraints[{i}]'
        if item == 'boundedness':
            out.append(('boundedness', {}))
            continue
        if not isinstance(item, Mapping) or len(item) != 1:
            raise _fail(where, f'must be one of {list(_CONSTRAINTS)}, got {item!r}')
        (key, value), = item.items()
        if key not in _CONSTRAINTS:
            raise _fail(f'{where}.{key}',
                        f'unknown constraint (allowed: {", ".join(_CONSTRAINTS)})')
        if key == 'total_distance':
            out.append((key, {'value': _number(f'{where}.{key}', value)}))
        elif key in ('final_velocity', 'final_position'):
            spec = _mapping(f'{where}.{key}', value, ('time', 'value'))
            for sub in ('time', 'value'):
                if sub not in spec:
                    raise _fail(f'{where}.{key}.{sub}', 'is required')
            time = _number(f'{where}.{key}.time', spec['time'])
            if time < t0:
                raise _fail(f'{where}.{key}.time', f'{time} lies before the initial time {t0}')
            out.append((key, {'time': time, 'value': _number(f'{where}.{key}.value',
                                                             spec['value'])}))
        else:
            out.append(('boundedness', {}))
    return tuple(out)


def _parse_nullspace(raw: Any) -> dict:
    ns = _mapping('nullspace', raw, ('k', 'v', 'cost'))
    if len(ns) > 1:
        raise _fail('nullspace', f'give at most one of k, v, cost; got {sorted(ns)}')
    out: dict = {}
    if 'k' in ns:
        out['k'] = _numbers('nullspace.k', ns['k'])
    if 'v' in ns:
        out['v'] = _numbers('nullspace.v', ns['v'])
    if 'cost' in ns:
        cost = _mapping('nullspace.cost', ns['cost'], ('weights', 'reference'))
        out['cost'] = {key: _numbers(f'nullspace.cost.{key}', cost[key]) for key in cost}
        for i, w in enumerate(out['cost'].get('weights', [])):
            if w <= 0.0:
                raise _fail(f'nullspace.cost.weights[{i}]', f'must be > 0, got {w}')
    return out


def _parse_swing(raw: Any, scenario: Scenario) -> SwingSpec | None:
    if raw is None:
        return None
    sw = _mapping('swing', raw, ('body_mass', 'swing_mass', 'apex', 'height_profile',
                                 'end_time', 'terms'))
    if scenario.basis != 'step':
        raise _fail('swing', "swing compensation is defined here for the 'step' basis "
                    '(point feet, as in IV-C)')
    for key in ('body_mass', 'swing_mass', 'end_time'):
        if key not in sw:
            raise _fail(f'swing.{key}', 'is required')
    body = _number('swing.body_mass', sw['body_mass'], positive=True)
    leg = _number('swing.swing_mass', sw['swing_mass'], nonnegative=True)
    apex = _number('swing.apex', sw.get('apex', 0.05), nonnegative=True)
    profile = sw.get('height_profile', 'linear')
    if profile not in HEIGHT_PROFILES:
        raise _fail('swing.height_profile', f'must be one of {list(HEIGHT_PROFILES)}, got '
                    f'{profile!r}')
    end = _number('swing.end_time', sw['end_time'])
    if end <= scenario.steps[-1].time:
        raise _fail('swing.end_time', f'{end} must come after the last step time '
                    f'{scenario.steps[-1].time}')
    terms = sw.get('terms', list(SWING_TERMS))
    if not isinstance(terms, list):
        raise _fail('swing.terms', f'must be a list, got {terms!r}')
    for i, term in enumerate(terms):
        if term not in SWING_TERMS:
            raise _fail(f'swing.terms[{i}]', f'unknown term {term!r} (allowed: '
                        f'{", ".join(SWING_TERMS)})')
    return SwingSpec(body, leg, apex, profile, end, tuple(terms))


def _check_design(s: Scenario) -> None:
    free_time = [i for i, step in enumerate(s.steps) if step.free == 'time']
    if free_time:
        if len(free_time) > 1 or s.free_lengths:
            raise _fail('steps', 'a free time must be the only free parameter '
                        f'(free times at {free_time}, free lengths at {s.free_lengths})')
        if any(kind != 'boundedness' for kind, _ in s.constraints):
            raise _fail('constraints', 'a free step time satisfies boundedness only')
        if s.nullspace:
            raise _fail('nullspace', 'there is no null space with a free step time')
        if s.swing is not None:
            raise _fail('swing', 'swing compensation needs free lengths, not a free time')
    if s.velocity is None and (free_time or s.free_lengths):
        raise _fail('initial_state.velocity', "'bounded' needs all steps fixed")
    n_free = len(s.free_lengths)
    for key in ('v',):
        if key in s.nullspace and len(s.nullspace[key]) != n_free:
            raise _fail(f'nullspace.{key}', f'must have {n_free} entries (one per free step), '
                        f'got {len(s.nullspace[key])}')
    for key, values in s.nullspace.get('cost', {}).items():
        if len(values) != n_free:
            raise _fail(f'nullspace.cost.{key}', f'must have {n_free} entries (one per free '
                        f'step), got {len(values)}')


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Raises:
        ScenarioError: an unreadable file, invalid YAML, or a bad key or value.
    """
    import yaml

    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        raise ScenarioError(f'cannot read scenario {str(path)!r}: {exc.strerror}') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path.name}: invalid YAML: {exc}') from None
    return parse_scenario(data, name=path.stem)


# ----------------------------------------------------------------------------- planning
@dataclass(frozen=True)
class ScenarioPlan:
    """A solved scenario.

    Attributes:
        scenario: The input.
        alpha: All step lengths [m], designed and fixed.
        step_times: All step times :math:`t_i` [s] (a free time already moved).
        zmp: Desired (total) ZMP [m].
        driving_zmp: The ZMP the CoM is planned for: ``zmp``, or the equivalent ZMP (23).
        com: The CoM motion from the actual initial state.
        capturable: Whether the design absorbed the initial state.
        ratio: :math:`\\rho` of (15) for a free time, else None.
        result: The :class:`~bipedplan_ros.core.design.DesignResult` (None without free lengths).
        C, b, constraint_names: The solved system (None without free lengths).
        swing: The swing motion and its mass model, or None.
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
    swing: tuple[SwingMotion, TwoMassModel] | None = None

    @property
    def residual(self) -> float:
        """:math:`\\|C\\alpha - b\\|`, or the boundedness error for a fixed/timed ZMP [m]."""
        if self.result is not None:
            return self.result.residual
        return abs(self.com.boundedness_error)

    def sample(self) -> dict[str, Any]:
        """Sampled trajectories and the design figures, as plain lists (JSON-ready)."""
        s = self.scenario
        count = int(round(s.duration / s.sample_period)) + 1
        t = s.t0 + np.arange(count) * s.sample_period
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


def _velocity(s: Scenario, com: LipTrajectory) -> float:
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
    if s.basis == 'step':
        return [step_basis(step.time) for step in s.steps]
    windows = [step.window or (step.time, step.time) for step in s.steps]
    return [cubic_basis(a, b) for a, b in windows]


def plan_scenario(s: Scenario) -> ScenarioPlan:
    """Solve a scenario: the one-step timing (13), or :math:`C\\alpha = b` over free lengths.

    Raises:
        DesignError: singular/inconsistent constraints, infeasible bounds, or a state that a
            free step time cannot absorb (the message carries the reason and :math:`\\rho`).
    """
    try:
        return _plan(s)
    except BipedplanError:
        raise
    except (ValueError, ArithmeticError) as exc:  # pragma: no cover - defensive
        raise DesignError(f'scenario {s.name!r} could not be solved: {exc}', math.nan) from exc


def _plan(s: Scenario) -> ScenarioPlan:
    bases = _step_bases(s)
    times = np.array([step.time for step in s.steps])
    # A free length has no value yet (0 until designed); a free time keeps its length.
    lengths = [0.0 if step.length is None else step.length for step in s.steps]
    omega = s.omega
    velocity = _velocity_or_nan(s)
    free = s.free_lengths
    i_time = s.free_time

    if i_time is not None:
        others = PiecewisePolynomial.constant(s.initial_zmp)
        for i, (u, a) in enumerate(zip(bases, lengths)):
            if i != i_time:
                others = others + u * a
        latest = None
        if i_time + 1 < len(bases):
            u = bases[i_time]
            latest = float(bases[i_time + 1].breaks[0] - (u.breaks[-1] - u.breaks[0]))
        timing: StepTiming = variable_step_time(bases[i_time], lengths[i_time], omega,
                                                s.position, velocity, s.t0, others, latest)
        if not timing.capturable or timing.basis is None:
            raise DesignError(f'not capturable by moving step {i_time} in time: '
                              f'{timing.reason}', residual=math.nan,
                              details={'ratio': timing.ratio})
        bases[i_time] = timing.basis
        times[i_time] += timing.delay or 0.0
        zmp = others + timing.basis * lengths[i_time]
        com = LipTrajectory(omega, zmp, s.t0, s.position, velocity)
        return ScenarioPlan(s, np.array(lengths, float), times, zmp, zmp, com, True,
                            timing.ratio, None, None, None, ('boundedness',))

    fixed = [i for i in range(len(bases)) if i not in free]
    offset = PiecewisePolynomial.constant(s.initial_zmp)
    for i in fixed:
        offset = offset + bases[i] * lengths[i]
    total = ZmpFamily(offset, tuple(bases[i] for i in free))
    driving = total
    swing = None
    if s.swing is not None:
        all_steps = ZmpFamily.from_bases(bases, s.initial_zmp)
        motion = walking_swing(times.tolist(), s.t0, s.swing.end_time, s.swing.apex, s.initial_zmp,
                               s.swing.height_profile)
        model = TwoMassModel(s.swing.body_mass, s.swing.swing_mass, s.gravity)
        eq_all = equivalent_zmp_family(all_steps, motion.x, motion.z, model, s.swing.terms)
        # The lengths that are not free go into the offset.
        driving = _restrict(eq_all, free, lengths)
        swing = (motion, model)

    if not free:
        if s.velocity is None:
            velocity = omega * (float(driving.offset.x_u_star(s.t0, omega)) - s.position)
        com = LipTrajectory(omega, driving.offset, s.t0, s.position, velocity)
        bounded = abs(com.boundedness_error) <= 1e-9
        return ScenarioPlan(s, np.array(lengths, float), times, total.offset, driving.offset,
                            com, bounded, None, None, None, None, (), swing)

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
    C, b = stack(rows)
    options: dict[str, Any] = {}
    if 'k' in s.nullspace:
        options['k'] = s.nullspace['k']
    if 'v' in s.nullspace:
        options['v'] = s.nullspace['v']
    if 'cost' in s.nullspace:
        options.update(s.nullspace['cost'])
    lower = [s.steps[i].bounds[0] for i in free]
    upper = [s.steps[i].bounds[1] for i in free]
    if any(math.isfinite(x) for x in lower + upper):
        options.update(lower=lower, upper=upper)
    try:
        result = solve_design(C, b, **options)
    except InvalidInput as exc:
        raise ScenarioError(f'nullspace: {exc}') from None
    alpha = np.array([0.0 if a is None else a for a in lengths], float)
    alpha[free] = result.alpha
    zmp = total.zmp(result.alpha)
    drive = driving.zmp(result.alpha)
    com = LipTrajectory(omega, drive, s.t0, s.position, velocity)
    return ScenarioPlan(s, alpha, times, zmp, drive, com, True, None, result, C, b,
                        tuple(r.name for r in rows), swing)


def _restrict(family: ZmpFamily, free: list[int], lengths: list) -> ZmpFamily:
    """Fix the parameters not in ``free`` to their ``lengths`` (into the offset)."""
    offset = family.offset
    for i, u in enumerate(family.bases):
        if i not in free:
            offset = offset + u * lengths[i]
    return ZmpFamily(offset, tuple(family.bases[i] for i in free))
