# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Planner parameters: one frozen dataclass, shared by the Python API and the node.

Every field is a ROS parameter of ``planner_node`` with the same name (contract section 2);
``PARAMETER_INFO`` carries the description and range each is declared with.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
import math
import numbers
from pathlib import Path
from typing import Any, Mapping

from ..exceptions import ParameterError

ZMP_BASES = ('step', 'cubic')


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the online planner; units in brackets."""

    world_frame: str = 'world'          # frame of states, goals and references
    com_height: float = 0.8             # [m] constant CoM height z_c of the LIP
    gravity: float = 9.81               # [m/s^2]
    step_duration: float = 0.5          # [s] nominal time between touchdowns
    double_support_ratio: float = 0.2   # [-] share of a step spent shifting the ZMP (cubic)
    zmp_basis: str = 'cubic'            # 'step' (point feet) or 'cubic' (Fig. 1)
    nominal_step_length: float = 0.2    # [m] forward step when walking to a goal
    max_step_length: float = 0.4        # [m] largest forward/backward foothold increment
    nominal_step_width: float = 0.2     # [m] lateral distance between the feet
    min_step_width: float = 0.1         # [m] smallest lateral distance (feet never cross)
    max_step_width: float = 0.4         # [m] largest lateral distance
    min_step_duration: float = 0.3      # [s] shortest time to the next touchdown
    horizon_steps: int = 6              # [-] footsteps planned ahead
    sample_period: float = 0.04         # [s] spacing of the published reference poses
    replan_on_state: bool = True        # re-solve from every measured state
    state_timeout: float = 0.5          # [s] state older than this is stale
    swing_compensation: bool = False    # plan the body CoM for the equivalent ZMP (23)
    total_mass: float = 60.0            # [kg] whole robot, M + m
    swing_leg_mass: float = 6.0         # [kg] swing leg m
    swing_height: float = 0.05          # [m] apex of the swing foot
    control_delay: float = 0.0          # [s] from a state's stamp to when a plan acts
    zmp_lag: float = 0.0                # [s] time constant of the robot's ZMP after its reference
    state_filter_time: float = 0.0      # [s] time constant of the state estimator (0: none)
    omega_estimation_time: float = 0.0  # [s] memory of the natural-frequency estimate (0: none)
    foothold_freeze_time: float = 0.0   # [s] the next foothold stays put this long before it lands
    swing_foot_acceleration: float = 0.0  # [m/s^2] extra a swinging foot can give (0: any)

    @property
    def omega(self) -> float:
        """Natural frequency of the LIP [1/s], sqrt(g / z_c)."""
        return math.sqrt(self.gravity / self.com_height)

    def replace(self, **changes: Any) -> 'PlannerParams':
        """Return a validated copy with some fields changed."""
        return from_mapping(changes, base=self)

    def __post_init__(self) -> None:
        self.validate()          # (checked where made: a bad value never reaches a replan)

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first bad value."""
        for f in fields(self):
            info = PARAMETER_INFO[f.name]
            value = getattr(self, f.name)
            _check_type(f.name, f.type, value)
            if f.type in ('float', float) and not math.isfinite(value):
                raise ParameterError(f'{f.name} must be finite, got {value!r}')
            lo, hi = info.get('range', (None, None))
            if lo is not None and not lo <= value <= hi:
                raise ParameterError(f'{f.name}={value!r} is outside [{lo}, {hi}]')
        if self.zmp_basis not in ZMP_BASES:
            raise ParameterError(f'zmp_basis={self.zmp_basis!r} is not one of {ZMP_BASES}')
        if not self.world_frame:
            raise ParameterError('world_frame must not be empty')
        if self.min_step_width > self.max_step_width:
            raise ParameterError(
                f'min_step_width={self.min_step_width} exceeds max_step_width='
                f'{self.max_step_width}')
        if not self.min_step_width <= self.nominal_step_width <= self.max_step_width:
            raise ParameterError(
                f'nominal_step_width={self.nominal_step_width} is outside '
                f'[min_step_width, max_step_width]=[{self.min_step_width}, '
                f'{self.max_step_width}]')
        if self.nominal_step_length > self.max_step_length:
            raise ParameterError(
                f'nominal_step_length={self.nominal_step_length} exceeds max_step_length='
                f'{self.max_step_length}')
        if self.min_step_duration > self.step_duration:
            raise ParameterError(
                f'min_step_duration={self.min_step_duration} exceeds step_duration='
                f'{self.step_duration}')
        if self.swing_leg_mass >= self.total_mass:
            raise ParameterError(
                f'swing_leg_mass={self.swing_leg_mass} must be below total_mass='
                f'{self.total_mass}')


#: Description and inclusive range of every parameter, as the node declares them.
PARAMETER_INFO: dict[str, dict[str, Any]] = {
    'world_frame': {'description': 'Frame of com_state, goals and all references.'},
    'com_height': {'description': 'Constant CoM height z_c of the LIP [m].',
                   'range': (0.05, 5.0)},
    'gravity': {'description': 'Gravity acceleration [m/s^2].', 'range': (0.1, 30.0)},
    'step_duration': {'description': 'Nominal time between two touchdowns [s].',
                      'range': (0.05, 5.0)},
    'double_support_ratio': {
        'description': 'Share of a step in which the ZMP shifts between the feet (cubic basis).',
        'range': (0.0, 1.0)},
    'zmp_basis': {'description': "ZMP basis: 'step' (Heaviside) or 'cubic' "
                                 '(constant/cubic/constant, Fig. 1).'},
    'nominal_step_length': {'description': 'Forward step length when walking to a goal [m].',
                            'range': (0.0, 2.0)},
    'max_step_length': {'description': 'Largest foothold increment along the heading [m].',
                        'range': (0.01, 2.0)},
    'nominal_step_width': {'description': 'Nominal lateral distance between the feet [m].',
                           'range': (0.0, 2.0)},
    'min_step_width': {'description': 'Smallest lateral distance between the feet [m].',
                       'range': (0.0, 2.0)},
    'max_step_width': {'description': 'Largest lateral distance between the feet [m].',
                       'range': (0.0, 2.0)},
    'min_step_duration': {'description': 'Shortest admissible time to the next touchdown [s].',
                          'range': (0.01, 5.0)},
    'horizon_steps': {'description': 'Number of footsteps planned ahead.', 'range': (1, 50)},
    'sample_period': {'description': 'Time between two poses of the reference paths [s].',
                      'range': (0.001, 1.0)},
    'replan_on_state': {'description': 'Re-solve the boundedness constraint from every state.'},
    'state_timeout': {'description': 'A state older than this is stale [s].',
                      'range': (0.001, 60.0)},
    'swing_compensation': {'description': 'Plan the CoM for the equivalent ZMP of the swing leg.'},
    'total_mass': {'description': 'Total robot mass M + m [kg].', 'range': (0.1, 1000.0)},
    'swing_leg_mass': {'description': 'Mass m of the swing leg [kg].', 'range': (0.0, 500.0)},
    'swing_height': {'description': 'Apex height of the swing foot [m].', 'range': (0.0, 1.0)},
    'control_delay': {'description': "Time from a state's stamp to the moment the robot can "
                                     'act on a new plan [s]; the planner plans from the state '
                                     'predicted over it.', 'range': (0.0, 0.5)},
    'zmp_lag': {'description': "Time constant of the first-order lag of the robot's ZMP after "
                               'the reference [s]; the planner plans the reference so that the '
                               'lagged ZMP keeps the CoM bounded (0: not told: identified with '
                               'the natural frequency when omega_estimation_time is set, else '
                               'applied at once).',
                'range': (0.0, 0.5)},
    'state_filter_time': {'description': 'Time constant of the state estimator [s]: measured '
                                         'states are filtered against the LIP under the ZMP '
                                         'already committed (0: planned from as measured).',
                          'range': (0.0, 1.0)},
    'omega_estimation_time': {'description': "Memory of the estimate of the robot's own natural "
                                             'frequency, identified from its motion [s]; the '
                                             'capture point is measured with it, and with '
                                             'zmp_lag 0 the ZMP lag is identified too (0: '
                                             "the model's, no lag).", 'range': (0.0, 60.0)},
    'foothold_freeze_time': {'description': 'The next foothold (position and touchdown time) '
                                            'no longer moves this long before its touchdown '
                                            '[s]: what the swing foot can still follow; later '
                                            'steps absorb what it cannot (0: it moves until '
                                            'it lands).', 'range': (0.0, 1.0)},
    'swing_foot_acceleration': {
        'description': 'The extra acceleration a swinging foot can give to follow its moving '
                       'foothold [m/s^2]: between two states the next foothold moves by at most '
                       'this times the time to its touchdown squared over 10/sqrt(3) (the '
                       'peak acceleration of a minimum-jerk swing), along each axis of its '
                       'step; later steps and the timing absorb the rest (0: no limit).',
        'range': (0.0, 10000.0)},
}


def from_mapping(values: Mapping[str, Any], base: PlannerParams | None = None) -> PlannerParams:
    """Build validated :class:`PlannerParams` from a mapping (e.g. the node's parameters).

    Unknown names and values of the wrong type raise :class:`ParameterError`; integers are
    accepted where a float is expected.
    """
    base = base or PlannerParams()
    kinds = {f.name: f.type for f in fields(PlannerParams)}
    changes: dict[str, Any] = {}
    for name, value in values.items():
        if name not in kinds:
            raise ParameterError(f'unknown parameter {name!r}')
        _check_type(name, kinds[name], value)
        if kinds[name] in ('float', float):
            value = float(value)
        elif kinds[name] in ('int', int):
            value = int(value)
        changes[name] = value
    return dataclasses.replace(base, **changes)       # (validated by __post_init__)


def _check_type(name: str, kind: Any, value: Any) -> None:
    """:class:`ParameterError` unless ``value`` is of the parameter's type.

    An integer is a number; a bool is neither.
    """
    if kind in ('float', float):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ParameterError(f'{name} must be a number, got {value!r}')
    elif kind in ('int', int):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ParameterError(f'{name} must be an integer, got {value!r}')
    elif kind in ('bool', bool):
        if not isinstance(value, bool):
            raise ParameterError(f'{name} must be true or false, got {value!r}')
    elif kind in ('str', str) and not isinstance(value, str):
        raise ParameterError(f'{name} must be a string, got {value!r}')


def params_file_values(path: Any) -> dict[str, Any]:
    """The parameters of a ``--ros-args --params-file`` YAML file.

    Every node section's ``ros__parameters`` merged in file order (``/**`` and named nodes alike).
    """
    import yaml

    data = yaml.safe_load(Path(path).read_text()) or {}
    values: dict[str, Any] = {}
    for section in data.values():
        if isinstance(section, dict):
            values.update(section.get('ros__parameters', {}))
    return values
