# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Simultaneous CoM/ZMP design: Section III of the paper as a library.

The desired ZMP is an affine family in the design parameters :math:`\alpha` (eq. (16)),

.. math:: p(t) = p_0(t) + \sum_i \alpha_i u_i(t),

every specification the paper uses is one row of :math:`C\alpha = b`, and the CoM follows
in closed form from the actual initial state. The parts, each in its module:

- :mod:`~bipedplan_ros.core.family`: the family (16), :class:`ZmpFamily`;
- :mod:`~bipedplan_ros.core.rows`: the rows -- boundedness (4)/(17), final CoM velocity or
  position, total distance, fixed steps -- and :func:`stack`;
- :mod:`~bipedplan_ros.core.solve`: :func:`solve_design` (square, underdetermined (19)-(20)
  with a null-space vector, the kernel coordinates of IV-B or a cost, and bounds);
- :mod:`~bipedplan_ros.core.one_step`: the one-variable-step closed forms (10)-(15).

This module re-exports them and joins them in :func:`design`: stack the rows, solve, and
build the CoM motion. No quadrature and no time stepping happen here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .basis import PiecewisePolynomial
from .family import ZmpFamily as ZmpFamily
from .lip import LipTrajectory
from .one_step import capture_point_step as capture_point_step
from .one_step import StepTiming as StepTiming
from .one_step import variable_step_length as variable_step_length
from .one_step import variable_step_time as variable_step_time
from .rows import boundedness_row as boundedness_row
from .rows import Constraint as Constraint
from .rows import final_position_row as final_position_row
from .rows import final_velocity_row as final_velocity_row
from .rows import fixed_step_row as fixed_step_row
from .rows import stack as stack
from .rows import total_distance_row as total_distance_row
from .solve import DesignResult as DesignResult
from .solve import paper_nullspace_vectors as paper_nullspace_vectors
from .solve import RESIDUAL_TOL as RESIDUAL_TOL
from .solve import solve_design as solve_design
from ..exceptions import InvalidInput


@dataclass(frozen=True)
class Design:
    r"""A solved design: the ZMP, the bounded CoM from the actual initial state.

    Attributes:
        omega: LIP natural frequency [1/s].
        family: The family the LIP is driven by (the equivalent ZMP with a swing leg).
        alpha: The design parameters.
        zmp: The ZMP driving the CoM, :math:`p_0 + \sum_i \alpha_i u_i` [m].
        com: The CoM motion from the initial state.
        result: The :class:`DesignResult` (residual, rank, null-space dimension).
        C, b: The system that was solved.
        names: One label per row.
    """

    omega: float
    family: ZmpFamily
    alpha: np.ndarray
    zmp: PiecewisePolynomial
    com: LipTrajectory
    result: DesignResult
    C: np.ndarray
    b: np.ndarray
    names: tuple[str, ...]


def design(family: ZmpFamily, constraints: Sequence[Constraint], omega: float, t0: float,
           position: float, velocity: float, **solve_options: Any) -> Design:
    """Stack ``constraints``, solve them (:func:`solve_design`) and build the CoM motion.

    ``solve_options`` are passed to :func:`solve_design`.
    """
    C, b = stack(constraints)
    if C.shape[1] != family.size:
        raise InvalidInput(f'constraint rows have {C.shape[1]} entries for a family of '
                           f'{family.size} parameters')
    result = solve_design(C, b, **solve_options)
    zmp = family.zmp(result.alpha)
    com = LipTrajectory(omega, zmp, t0, position, velocity)
    return Design(float(omega), family, result.alpha, zmp, com, result, C, b,
                  tuple(c.name for c in constraints))
