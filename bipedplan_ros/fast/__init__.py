# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Compiled kernels (numba) of the replan and of the closed-form evaluation.

Each beside the plain numpy formula it implements.

| module | kernels | the numpy formula beside them |
|---|---|---|
| :mod:`.unit` | ``boundedness_weights`` | :class:`UnitTransition` (x_u*, F of a transition) |
| :mod:`.pieces` | ``piece_tables``, ``evaluate_pieces``, ``affine_rows`` | ``superposition`` |
|  | ``lip_propagate`` | ``superposition`` |
| :mod:`.qp` | ``factor_limits``, ``parametric_*``, ``settle_limits`` | ``*_reference`` |
|  | ``settle_point`` (the settle, then the minimiser) | ``settle_limits`` |
|  | ``zonotope_interval`` | :mod:`bipedplan_ros.core.qp` |
| :mod:`.horizon` | ``horizon_qp`` | ``horizon_qp_reference`` |
| :mod:`.state` | ``state_rows`` | ``state_rows_reference`` |
| :mod:`.closest` | ``active_set``, ``closest_plan``, ``boundedness_rows`` | :mod:`..core.qp` |
| :mod:`.tail` | ``project_tail`` | ``project_tail_reference`` |
| :mod:`.timing` | ``timing_shift_kernel`` | ``online.timing.timing_shift_reference`` |
|  | ``timing_adaptation`` | ``online.timing.timing_adaptation_reference`` |
| :mod:`.estimator` | ``estimator_update`` | ``online.estimator.StateEstimator(compiled=False)`` |
| :mod:`.feet` | ``foot_poses``, ``sole_poses`` | ``foot_poses_reference`` |
| :mod:`.sampling` | ``sample_references`` (tables, pieces, soles) | ``Plan.evaluate``, ``feet`` |
| :mod:`.poses` | ``write_poses`` (a serialized Path's poses) | ``rclpy.serialization`` |
| :mod:`.replan` | ``replan_step`` (the above at once), ``replan_walk`` (+ tail) | steps |
|  | ``replan_settle`` (+ settle), ``replan_closest`` (+ closest plan) | ``exact`` |

(The ``*_reference`` of :mod:`.qp` use numpy's inverse.)

Result codes: :class:`~.status.Status`. How they compile: :mod:`._jit`.
"""

from ._jit import COMPILED
from .closest import active_set, boundedness_rows, closest_plan, zonotope_interval
from .estimator import estimator_update
from .feet import foot_poses, sole_poses
from .horizon import horizon_qp, HorizonInput, HorizonOutput
from .pieces import (affine_rows, evaluate_pieces, EXP_CLIP, first_bad_sample, lip_propagate,
                     piece_tables, PieceMap, superposition, TABLE_EXPONENT, tables_and_evaluate)
from .poses import write_poses
from .qp import factor_limits, parametric_candidate, parametric_solve, settle_limits, settle_point
from .replan import replan_closest, replan_settle, replan_step, replan_walk, scratch_layout
from .sampling import sample_references
from .state import state_rows
from .status import Status
from .tail import project_tail
from .timing import timing_adaptation, timing_shift_kernel
from .unit import boundedness_weights, N_CONSTANTS, unit_constants, UnitTransition

KERNELS = ('boundedness_weights', 'parametric_solve', 'parametric_candidate', 'factor_limits',
           'horizon_qp',
           'affine_rows', 'piece_tables', 'evaluate_pieces', 'tables_and_evaluate',
           'first_bad_sample', 'project_tail', 'foot_poses', 'state_rows', 'scratch_layout',
           'replan_step', 'replan_walk', 'zonotope_interval', 'active_set', 'settle_limits',
           'sole_poses', 'boundedness_rows', 'closest_plan', 'timing_shift_kernel',
           'estimator_update', 'lip_propagate', 'timing_adaptation', 'settle_point',
           'replan_settle', 'replan_closest', 'sample_references', 'write_poses')

__all__ = ['COMPILED', 'EXP_CLIP', 'HorizonInput', 'HorizonOutput', 'KERNELS', 'N_CONSTANTS',
           'PieceMap', 'Status', 'TABLE_EXPONENT', 'UnitTransition', 'affine_rows',
           'boundedness_rows', 'boundedness_weights', 'active_set', 'closest_plan',
           'estimator_update',
           'evaluate_pieces', 'factor_limits',
           'first_bad_sample', 'foot_poses', 'horizon_qp', 'lip_propagate', 'parametric_candidate',
           'parametric_solve', 'piece_tables', 'project_tail', 'replan_closest',
           'replan_settle', 'replan_step', 'replan_walk', 'sample_references',
           'scratch_layout',
           'settle_limits', 'settle_point', 'sole_poses', 'state_rows', 'superposition',
           'tables_and_evaluate',
           'timing_adaptation', 'timing_shift_kernel', 'unit_constants', 'write_poses',
           'zonotope_interval']
