# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Reading and validating scenario files (the format is in :mod:`.spec`).

Every check names the bad key by its path (``steps[1].time``) in a
:class:`~bipedplan_ros.exceptions.ScenarioError`; a valid file gives a
:class:`~bipedplan_ros.tools.scenario.spec.Scenario`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

from .spec import MAX_GRAVITY, MAX_MASS, MAX_OMEGA, MAX_TIME, Scenario, StepSpec, SwingSpec
from ...core.basis import cubic_basis
from ...core.constants import GRAVITY, MAX_POSITION, MAX_SPEED
from ...core.swing import HEIGHT_PROFILES, SWING_TERMS
from ...exceptions import InvalidInput, ScenarioError

_TOP_KEYS = ('name', 'description', 'model', 'basis', 'initial_state', 'initial_zmp', 'steps',
             'constraints', 'nullspace', 'swing', 'output')
_CONSTRAINTS = ('boundedness', 'final_velocity', 'final_position', 'total_distance')
# The largest sensible magnitude of a value by its unit (beyond it the value is absurd).
_LIMITS = {'m': MAX_POSITION, 'm/s': MAX_SPEED, 's': MAX_TIME, '1/s': MAX_OMEGA,
           'm/s^2': MAX_GRAVITY, 'kg': MAX_MASS}


def _fail(where: str, message: str) -> ScenarioError:
    """The error for the key at path ``where``."""
    return ScenarioError(f'{where}: {message}')


def _mapping(where: str, value: Any, allowed: tuple[str, ...]) -> Mapping[str, Any]:
    """``value`` as a mapping with only ``allowed`` keys (None: empty)."""
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise _fail(where, f'must be a mapping, got {value!r}')
    for key in value:
        if key not in allowed:
            raise _fail(f'{where}.{key}' if where else str(key),
                        f'unknown key (allowed: {", ".join(allowed)})')
    return value


def _number(where: str, value: Any, unit: str | None = None, *, positive: bool = False,
            nonnegative: bool = False) -> float:
    """``value`` as a finite float, optionally > 0 or >= 0, within the limit of its ``unit``.

    A string that reads as a number is one (YAML 1.1 reads ``1e-3`` as a string); a bool
    is not. ``unit`` (a key of ``_LIMITS``) bounds the magnitude; None: no bound.
    """
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise _fail(where, f'must be a number, got {value!r}') from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(where, f'must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value):
        raise _fail(where, f'must be finite, got {value!r}')
    if unit is not None and abs(value) > _LIMITS[unit]:
        raise _fail(where, f'{value:g} {unit} is an absurd magnitude (at most '
                    f'{_LIMITS[unit]:g} {unit})')
    if positive and value <= 0.0:
        raise _fail(where, f'must be > 0, got {value!r}')
    if nonnegative and value < 0.0:
        raise _fail(where, f'must be >= 0, got {value!r}')
    return value


def _numbers(where: str, value: Any, size: int | None = None,
             unit: str | None = None) -> list[float]:
    """A number or a list of numbers as a list (of ``size`` entries when given)."""
    if isinstance(value, (int, float, str)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise _fail(where, f'must be a number or a list of numbers, got {value!r}')
    out = [_number(f'{where}[{i}]', x, unit) for i, x in enumerate(value)]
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

    omega, com_height, gravity = _parse_model(top.get('model'))

    basis = _mapping('basis', top.get('basis'), ('kind', 'double_support'))
    kind = basis.get('kind', 'step')
    if kind not in ('step', 'cubic'):
        raise _fail('basis.kind', f"must be 'step' or 'cubic', got {kind!r}")
    double_support = _number('basis.double_support', basis.get('double_support', 0.0), 's',
                             nonnegative=True)

    state = _mapping('initial_state', top.get('initial_state'),
                     ('time', 'position', 'velocity'))
    t0 = _number('initial_state.time', state.get('time', 0.0), 's')
    if 'position' not in state:
        raise _fail('initial_state.position', 'is required')
    position = _number('initial_state.position', state['position'], 'm')
    raw_velocity = state.get('velocity', 0.0)
    velocity = (None if raw_velocity == 'bounded'
                else _number('initial_state.velocity', raw_velocity, 'm/s'))
    initial_zmp = _number('initial_zmp', top.get('initial_zmp', 0.0), 'm')

    steps = _parse_steps(top.get('steps'), t0, kind, double_support)
    constraints = _parse_constraints(top.get('constraints', ['boundedness']), t0)
    nullspace = _parse_nullspace(top.get('nullspace'))
    output = _mapping('output', top.get('output'), ('duration', 'sample_period'))
    duration = _number('output.duration', output.get('duration', 2.0), 's', positive=True)
    period = _number('output.sample_period', output.get('sample_period', 0.01), 's',
                     positive=True)
    if duration / period > 200000:
        raise _fail('output.sample_period', f'{period} gives more than 200000 samples')

    scenario = Scenario(name, description, omega, com_height, gravity, kind, double_support,
                        t0, position, velocity, initial_zmp, steps, constraints, nullspace,
                        None, duration, period)
    swing = _parse_swing(top.get('swing'), scenario)
    scenario = Scenario(**{**scenario.__dict__, 'swing': swing})
    _check_design(scenario)
    return scenario


def _parse_model(raw: Any) -> tuple[float, float, float]:
    """The ``model`` mapping as ``(omega, com_height, gravity)``.

    Exactly one of ``com_height`` and ``omega`` is given (the other follows from gravity),
    so the two cannot disagree.
    """
    model = _mapping('model', raw, ('com_height', 'gravity', 'omega'))
    gravity = _number('model.gravity', model.get('gravity', GRAVITY), 'm/s^2', positive=True)
    if ('com_height' in model) == ('omega' in model):
        raise _fail('model', 'give exactly one of com_height or omega')
    if 'omega' in model:
        omega = _number('model.omega', model['omega'], '1/s', positive=True)
        return omega, gravity / omega**2, gravity
    com_height = _number('model.com_height', model['com_height'], 'm', positive=True)
    omega = math.sqrt(gravity / com_height)
    if omega > MAX_OMEGA:
        raise _fail('model.com_height', f'{com_height:g} m gives omega = {omega:g} 1/s, '
                    f'an absurd magnitude (at most {MAX_OMEGA:g} 1/s)')
    return omega, com_height, gravity


def _parse_steps(raw: Any, t0: float, kind: str,
                 double_support: float) -> tuple[StepSpec, ...]:
    """The ``steps`` list: times strictly increasing after ``t0``, lengths, windows, bounds."""
    if not isinstance(raw, list) or not raw:
        raise _fail('steps', f'must be a non-empty list, got {raw!r}')
    steps = []
    previous = t0
    for i, item in enumerate(raw):
        where = f'steps[{i}]'
        item = _mapping(where, item, ('time', 'length', 'free', 'window', 'bounds'))
        if 'time' not in item:
            raise _fail(f'{where}.time', 'is required')
        time = _number(f'{where}.time', item['time'], 's')
        if time <= previous:
            raise _fail(f'{where}.time', f'{time} must be greater than the previous time '
                        f'{previous} (step times strictly increasing after the initial time)')
        free = item.get('free')
        if free not in (None, 'length', 'time'):
            raise _fail(f'{where}.free', f"must be 'length' or 'time', got {free!r}")
        length = None
        if 'length' in item:
            length = _number(f'{where}.length', item['length'], 'm')
        elif free != 'length':
            raise _fail(f'{where}.length', 'is required for a step whose length is not free')
        window = _parse_window(i, item, kind, double_support, previous, time)
        bounds = _parse_bounds(where, item, free)
        steps.append(StepSpec(time, length, free, window, bounds))
        previous = time
    return tuple(steps)


def _parse_window(i: int, item: Mapping[str, Any], kind: str, double_support: float,
                  previous: float, time: float) -> tuple[float, float] | None:
    """Step ``i``'s cubic window (given, or centred in ``[previous, time]``), or None."""
    where = f'steps[{i}]'
    window = None
    if 'window' in item:
        if kind != 'cubic':
            raise _fail(f'{where}.window', "only a 'cubic' basis has a window")
        w = _numbers(f'{where}.window', item['window'], 2, 's')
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
    return window


def _parse_bounds(where: str, item: Mapping[str, Any], free: str | None
                  ) -> tuple[float, float]:
    """A free length's ``bounds: [lower, upper]`` (None for no bound) [m]."""
    if 'bounds' not in item:
        return (-math.inf, math.inf)
    if free != 'length':
        raise _fail(f'{where}.bounds', 'bounds apply to a free length only')
    b = item['bounds']
    if not isinstance(b, (list, tuple)) or len(b) != 2:
        raise _fail(f'{where}.bounds', f'must be [lower, upper], got {b!r}')
    lo = -math.inf if b[0] is None else _number(f'{where}.bounds[0]', b[0], 'm')
    hi = math.inf if b[1] is None else _number(f'{where}.bounds[1]', b[1], 'm')
    if lo > hi:
        raise _fail(f'{where}.bounds', f'lower {lo} exceeds upper {hi}')
    return (lo, hi)


def _parse_constraints(raw: Any, t0: float) -> tuple[tuple[str, dict], ...]:
    """The ``constraints`` list as ``(kind, {time, value})`` pairs."""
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
            out.append((key, {'value': _number(f'{where}.{key}', value, 'm')}))
        elif key in ('final_velocity', 'final_position'):
            spec = _mapping(f'{where}.{key}', value, ('time', 'value'))
            for sub in ('time', 'value'):
                if sub not in spec:
                    raise _fail(f'{where}.{key}.{sub}', 'is required')
            time = _number(f'{where}.{key}.time', spec['time'], 's')
            if time < t0:
                raise _fail(f'{where}.{key}.time', f'{time} lies before the initial time {t0}')
            unit = 'm/s' if key == 'final_velocity' else 'm'
            out.append((key, {'time': time, 'value': _number(f'{where}.{key}.value',
                                                             spec['value'], unit)}))
        else:
            out.append(('boundedness', {}))
    return tuple(out)


def _parse_nullspace(raw: Any) -> dict:
    """The ``nullspace`` mapping: at most one of ``k``, ``v`` and ``cost``."""
    ns = _mapping('nullspace', raw, ('k', 'v', 'cost'))
    if len(ns) > 1:
        raise _fail('nullspace', f'give at most one of k, v, cost; got {sorted(ns)}')
    out: dict = {}
    if 'k' in ns:
        out['k'] = _numbers('nullspace.k', ns['k'], unit='m')
    if 'v' in ns:
        out['v'] = _numbers('nullspace.v', ns['v'], unit='m')
    if 'cost' in ns:
        cost = _mapping('nullspace.cost', ns['cost'], ('weights', 'reference'))
        out['cost'] = {key: _numbers(f'nullspace.cost.{key}', cost[key],
                                     unit='m' if key == 'reference' else None)
                       for key in cost}
        for i, w in enumerate(out['cost'].get('weights', [])):
            if w <= 0.0:
                raise _fail(f'nullspace.cost.weights[{i}]', f'must be > 0, got {w}')
    return out


def _parse_swing(raw: Any, scenario: Scenario) -> SwingSpec | None:
    """The ``swing`` mapping (point feet only), or None without one."""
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
    body = _number('swing.body_mass', sw['body_mass'], 'kg', positive=True)
    leg = _number('swing.swing_mass', sw['swing_mass'], 'kg', nonnegative=True)
    apex = _number('swing.apex', sw.get('apex', 0.05), 'm', nonnegative=True)
    profile = sw.get('height_profile', 'linear')
    if profile not in HEIGHT_PROFILES:
        raise _fail('swing.height_profile', f'must be one of {list(HEIGHT_PROFILES)}, got '
                    f'{profile!r}')
    end = _number('swing.end_time', sw['end_time'], 's')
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
    """The checks across sections: what a free time excludes, sizes per free step."""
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
