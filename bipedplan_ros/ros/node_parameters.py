# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The ROS parameters of the nodes: their descriptors, declarations and checks.

``planner_node`` declares every field of :class:`~bipedplan_ros.online.params.PlannerParams`
with its description and range (``PARAMETER_INFO``), so that the standard parameter
services refuse an out-of-range value themselves; a change as a whole is validated by
``from_mapping``. ``sim_node`` declares a few numbers and switches, checked at start and
read-only but for ``paused``.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.parameter import Parameter

from ..core.constants import GRAVITY, MAX_POSITION
from ..exceptions import InvalidInput
from ..online.params import from_mapping, PARAMETER_INFO, PlannerParams, ZMP_BASES

__all__ = ['NODE_PARAMETERS', 'SIM_PARAMETERS', 'SIM_RUNTIME_PARAMETERS',
           'declare_hardware_id', 'declare_planner_parameters',
           'declare_sim_parameters', 'node_parameter_change', 'parameter_descriptor',
           'planner_params_change']

#: planner_node's parameters that are the node's, not the planner's.
NODE_PARAMETERS = ('use_sim_time', 'hardware_id')
#: sim_node's parameters: name -> (default, description, (low, high), or None for a string
#: or a bool).
SIM_PARAMETERS = {
    'rate': (500.0, 'Integration and com_state publishing rate [Hz].', (1.0, 5000.0)),
    'com_height': (0.8, 'Constant CoM height z_c of the pendulum [m].', (1e-3, 1e4)),
    'gravity': (GRAVITY, 'Gravity acceleration [m/s^2].', (1e-3, 1e4)),
    'initial_x': (0.0, 'Initial CoM x in world_frame [m].', (-MAX_POSITION, MAX_POSITION)),
    'initial_y': (0.0, 'Initial CoM y in world_frame [m].', (-MAX_POSITION, MAX_POSITION)),
    'world_frame': ('world', 'Frame of com_state and of the ZMP reference.', None),
    'publish_clock': (False, 'Publish the simulated time on /clock (rosgraph_msgs/Clock) '
                      'with every com_state.', None),
    'lockstep': (False, 'Advance one period only when the zmp_reference stamped with the '
                 'last com_state has arrived (or after lockstep_timeout), on its own time.',
                 None),
    'lockstep_timeout': (1.0, 'In lockstep, advance anyway after waiting this long for the '
                         'reference [s, wall clock]; reported on /diagnostics.',
                         (1e-3, 3600.0)),
    'initial_time': (0.0, 'In lockstep, the simulated time at start [s]; 0: the node clock '
                     'at start.', (0.0, 4e9)),
    'paused': (False, 'In lockstep, hold the time (the state still goes out); settable at '
               'run time.', None),
}
#: The sim_node parameters that may be set at run time (the others are read-only).
SIM_RUNTIME_PARAMETERS = frozenset({'paused'})


def parameter_descriptor(name: str) -> ParameterDescriptor:
    """The descriptor (description and range) planner parameter ``name`` is declared with."""
    info = PARAMETER_INFO[name]
    descriptor = ParameterDescriptor(name=name, description=info['description'])
    if name == 'zmp_basis':
        descriptor.additional_constraints = f'one of {", ".join(ZMP_BASES)}'
    elif name == 'world_frame':
        descriptor.additional_constraints = 'not empty'
    lo, hi = info.get('range', (None, None))
    if isinstance(lo, int) and isinstance(hi, int):
        descriptor.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    elif lo is not None:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return descriptor


def declare_planner_parameters(node: Any) -> PlannerParams:
    """Declare every planner parameter on ``node``; the parameters it was started with.

    Raises:
        InvalidInput: The values given at start are inconsistent as a whole.
    """
    defaults = PlannerParams()
    for name in PARAMETER_INFO:
        node.declare_parameter(name, getattr(defaults, name), parameter_descriptor(name))
    return from_mapping({name: node.get_parameter(name).value for name in PARAMETER_INFO})


def planner_params_change(parameters: Iterable[Parameter], base: PlannerParams,
                          apply: Callable[[PlannerParams], Any]) -> SetParametersResult:
    """Validate a parameter change as a whole and ``apply`` the new parameters (``base`` changed).

    The result answers the change: refused with the reason, or done.
    """
    changes = {}
    for parameter in parameters:
        if parameter.type_ == Parameter.Type.NOT_SET:
            return SetParametersResult(successful=False,
                                       reason=f'{parameter.name} cannot be undeclared')
        changes[parameter.name] = parameter.value
    try:
        apply(from_mapping(changes, base=base))
    except InvalidInput as error:
        return SetParametersResult(successful=False, reason=str(error))
    return SetParametersResult(successful=True)


def declare_hardware_id(node: Any) -> str:
    """Declare the read-only ``hardware_id`` of ``node``'s diagnostics.

    Its value, or the node's fully qualified name if it is empty (the default). Declared once: a
    managed node configured again keeps it.
    """
    if not node.has_parameter('hardware_id'):
        node.declare_parameter('hardware_id', '', ParameterDescriptor(
            description="hardware_id of the node's /diagnostics status (default: the "
            "node's fully qualified name)", read_only=True))
    return node.get_parameter('hardware_id').value or node.get_fully_qualified_name()


def node_parameter_change(parameters: Iterable[Parameter],
                          use_sim_time: bool) -> tuple[list[Parameter], bool]:
    """The planner parameters of a change.

    Also whether it switches ``use_sim_time`` (from ``use_sim_time``, its value now). rclpy checks
    that one's type and applies it.
    """
    changes = [p for p in parameters if p.name not in NODE_PARAMETERS]
    switched = any(p.name == 'use_sim_time' and p.value != use_sim_time for p in parameters)
    return changes, switched


def declare_sim_parameters(node: Any) -> dict[str, Any]:
    """Declare sim_node's parameters on ``node``; their values at start (numbers as float).

    Raises:
        ValueError: A value is not a finite number in its range (or an empty string, or
            not a bool where one is expected).
    """
    values = {}
    for name, (default, description, bounds) in SIM_PARAMETERS.items():
        # Numbers may be given as integers (-p rate:=1000): typed dynamically, checked here.
        node.declare_parameter(name, default, ParameterDescriptor(
            description=description, read_only=name not in SIM_RUNTIME_PARAMETERS,
            dynamic_typing=bounds is not None))
        value = node.get_parameter(name).value
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif bounds is None:
            ok = isinstance(value, str) and bool(value)
        else:
            ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
                  and math.isfinite(value) and bounds[0] <= value <= bounds[1])
        if not ok:
            raise ValueError(f'parameter {name}={value!r} must be ' + _expected(default, bounds))
        numeric = isinstance(value, int) and not isinstance(value, bool)
        values[name] = float(value) if numeric else value
    return values


def _expected(default: Any, bounds: tuple[float, float] | None) -> str:
    """What a sim_node parameter must be, for the message refusing it."""
    if isinstance(default, bool):
        return 'true or false'
    if bounds is None:
        return 'a non-empty string'
    return f'a number in [{bounds[0]:g}, {bounds[1]:g}]'
