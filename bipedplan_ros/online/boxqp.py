# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The names of bipedplan 0.1's ``boxqp`` module, for one release.

The exact solver lives in :mod:`bipedplan_ros.core.qp` (shared with the design), the
footstep QP of a horizon in :mod:`bipedplan_ros.online.parametric`.
"""

from .parametric import ParametricBoxQP
from ..core.qp import BoxQPResult, FEASIBILITY_TOL, PENALTY, solve_box_qp, zonotope_scale_interval

__all__ = ['FEASIBILITY_TOL', 'PENALTY', 'BoxQPResult', 'ParametricBoxQP', 'solve_box_qp',
           'zonotope_scale_interval']
