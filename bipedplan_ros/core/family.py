# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The affine ZMP family of eq. (16): what the design's parameters :math:`\alpha` move.

.. math:: p(t) = p_0(t) + \sum_i \alpha_i u_i(t)

:math:`p_0` collects everything that is fixed (the foothold before the first step, the
steps whose length is given) and :math:`u_i` are unit bases (step, cubic, or the
swing-compensated equivalents of :mod:`bipedplan_ros.core.swing`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .basis import ArrayLike, PiecewisePolynomial
from .checks import check_finite
from ..exceptions import InvalidInput


@dataclass(frozen=True)
class ZmpFamily:
    r"""An affine family of trajectories :math:`p(t) = p_0(t) + \sum_i \alpha_i u_i(t)` (16).

    Used for the desired ZMP, for the swing foot's horizontal motion (24) and for the
    equivalent ZMP (23); each is linear in the same :math:`\alpha`.

    Attributes:
        offset: The fixed part :math:`p_0` [m].
        bases: The unit bases :math:`u_i`, one per design parameter.
    """

    offset: PiecewisePolynomial
    bases: tuple[PiecewisePolynomial, ...]

    @classmethod
    def from_bases(cls, bases: Sequence[PiecewisePolynomial],
                   offset: PiecewisePolynomial | float = 0.0) -> 'ZmpFamily':
        """Build a family from bases and a fixed part (a trajectory or a constant [m])."""
        if not isinstance(offset, PiecewisePolynomial):
            offset = PiecewisePolynomial.constant(check_finite('offset', offset))
        return cls(offset, tuple(bases))

    @property
    def size(self) -> int:
        """Number of design parameters :math:`q`."""
        return len(self.bases)

    def _alpha(self, alpha: ArrayLike) -> np.ndarray:
        """``alpha`` as a checked float array of one entry per basis."""
        alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
        if alpha.shape != (self.size,):
            raise InvalidInput(f'alpha must have {self.size} entries, got shape {alpha.shape}')
        if not np.all(np.isfinite(alpha)):
            raise InvalidInput(f'alpha must be finite, got {alpha.tolist()}')
        return alpha

    def zmp(self, alpha: ArrayLike) -> PiecewisePolynomial:
        r"""The trajectory :math:`p_0 + \sum_i \alpha_i u_i` for parameters ``alpha``."""
        out = self.offset
        for a, u in zip(self._alpha(alpha), self.bases):
            if a != 0.0:
                out = out + u * float(a)
        return out

    def fixing(self, index: int, value: float) -> 'ZmpFamily':
        """The family with parameter ``index`` fixed to ``value`` (moved into the offset)."""
        value = check_finite('value', value)
        if not 0 <= index < self.size:
            raise InvalidInput(f'index {index} is outside 0..{self.size - 1}')
        bases = self.bases[:index] + self.bases[index + 1:]
        return ZmpFamily(self.offset + self.bases[index] * value, bases)

    def map(self, transform: Callable[[PiecewisePolynomial], PiecewisePolynomial]  # noqa: A003
            ) -> 'ZmpFamily':
        """Apply a linear map of trajectories to the offset and every basis."""
        return ZmpFamily(transform(self.offset), tuple(transform(u) for u in self.bases))
