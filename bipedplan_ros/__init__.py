# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""bipedplan: CoM/ZMP planning with the LIP boundedness constraint.

The names exported here are the numerical core and the online planner; importing this
package never imports rclpy (the nodes live in :mod:`bipedplan_ros.ros`).

The folders are the layers: ``core`` (the paper's maths), ``online`` (the planner),
``fast`` (compiled kernels), ``ros`` (nodes and messages), ``tools`` (command line, plots,
bring-up, benchmark).
"""

from . import _legacy
from .core.basis import (bump_height, cubic_basis, linear_height, PiecewisePolynomial,
                         quintic_basis, step_basis, zmp_basis)
from .core.design import (boundedness_row, capture_point_step, Constraint, Design, design,
                          DesignResult, final_position_row, final_velocity_row, fixed_step_row,
                          solve_design, stack, StepTiming, total_distance_row,
                          variable_step_length, variable_step_time, ZmpFamily)
from .core.footsteps import Footstep
from .core.lip import LipTrajectory, omega_from_height, stable_coordinate, unstable_coordinate
from .core.swing import equivalent_zmp_family, total_zmp, TwoMassModel, walking_swing
from .exceptions import (BipedplanError, DesignError, InvalidInput, ParameterError,
                         ScenarioError)
from .online.params import PlannerParams
from .online.plan import Plan
from .online.planner import Planner
from .tools.scenario import load_scenario, plan_scenario

_legacy.install()        # the 0.1 module paths (bipedplan_ros.planner, ...) for one release

__all__ = [
    'BipedplanError', 'Constraint', 'Design', 'DesignError', 'DesignResult', 'Footstep',
    'InvalidInput', 'LipTrajectory', 'ParameterError', 'PiecewisePolynomial', 'Plan',
    'Planner', 'PlannerParams', 'ScenarioError', 'StepTiming', 'TwoMassModel', 'ZmpFamily',
    'boundedness_row', 'bump_height', 'capture_point_step', 'cubic_basis', 'design',
    'equivalent_zmp_family', 'final_position_row', 'final_velocity_row', 'fixed_step_row',
    'linear_height', 'load_scenario', 'omega_from_height', 'plan_scenario', 'quintic_basis',
    'solve_design', 'stable_coordinate', 'stack', 'step_basis', 'total_distance_row',
    'total_zmp', 'unstable_coordinate', 'variable_step_length', 'variable_step_time',
    'walking_swing', 'zmp_basis',
]
