# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""How a plan evaluates its ZMP, CoM, CoM velocity and capture point in closed form."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..fast.pieces import evaluate_pieces, piece_tables, superposition, tables_and_evaluate
from ..fast.status import Status


class ClosedForm:
    """How a :class:`Plan` evaluates itself.

    Per piece with the compiled kernels (:mod:`bipedplan_ros.fast.pieces`) where they apply, else
    the superposition over all transitions. Uses the plan's fields ``t0``, ``omega``, ``position``,
    ``velocity``, ``unit``, ``transition_times``, ``zmp_values`` and its tables ``_pieces``.
    """

    def _closed_form(self, t: np.ndarray, t0: float | None = None,
                     position: np.ndarray | None = None,
                     velocity: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """ZMP, CoM, CoM velocity and capture point at ``t`` from the plan's state.

        Or from ``(position, velocity)`` at ``t0``: per piece (:mod:`bipedplan_ros.fast.pieces`)
        when the transitions do not overlap, else by :meth:`_superposition`.
        """
        if t.ndim != 1:
            if t.ndim == 0:
                return {k: v[0] for k, v in
                        self._closed_form(t[None], t0, position, velocity).items()}
            return self._superposition(t, t0, position, velocity)
        tables = self._pieces
        if tables is False:
            return self._superposition(t, t0, position, velocity)
        if t0 is not None:
            tables = self._piece_tables(float(t0), position, velocity)
            if tables is None:
                return self._superposition(t, t0, position, velocity)
        elif tables is None:
            return self._first_evaluation(t)
        return self._on_pieces(t, tables)

    def _on_pieces(self, t: np.ndarray, tables: tuple) -> dict[str, np.ndarray]:
        """The samples ``t`` (N,) on the piece tables ``tables``.

        (sources, breaks, starts, piece map, the time their exponentials are relative to.)
        """
        sources, breaks, starts, pm, t_ref = tables
        out = np.empty((4, t.shape[0], 2))
        try:
            evaluate_pieces(t, breaks, starts, t_ref, pm.consts, sources, out)
        except TypeError:                 # (not contiguous float64: converted first)
            evaluate_pieces(np.ascontiguousarray(t, dtype=float), breaks, starts, t_ref,
                            pm.consts, sources, out)
        return {'zmp': out[0], 'com': out[1], 'com_velocity': out[2], 'dcm': out[3]}

    def _table_arrays(self) -> tuple:
        """(piece map, transition times, ZMP values, the tables' buffers) for the kernels."""
        pm = self.unit.pieces
        times = np.ascontiguousarray(self.transition_times, dtype=float)
        return (pm, times, np.ascontiguousarray(self.zmp_values, dtype=float),
                *pm.buffers(len(times)))

    def _first_evaluation(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """The tables of the plan's own state and the samples ``t``, in one kernel call."""
        if self.unit.w != self.omega:
            self._pieces = False
            return self._superposition(t)
        pm, times, values, breaks, starts, sources = self._table_arrays()
        out = np.empty((4, len(t), 2))
        status = tables_and_evaluate(
            np.ascontiguousarray(t), times, values, float(self.t0),
            np.ascontiguousarray(self.position, dtype=float),
            np.ascontiguousarray(self.velocity, dtype=float), pm.consts, breaks, starts,
            sources, out)
        if status != Status.OK:
            self._pieces = False
            return self._superposition(t)
        self._pieces = (sources, breaks, starts, pm, float(self.t0))
        return {'zmp': out[0], 'com': out[1], 'com_velocity': out[2], 'dcm': out[3]}

    def _piece_tables(self, t0: float, position: Any, velocity: Any) -> tuple | None:
        """The piece tables of the solution through ``(position, velocity)`` at ``t0``.

        Those of the plan's own state come with the solve or the first evaluation; None where they
        do not apply (:func:`~bipedplan_ros.fast.pieces.piece_tables`).
        """
        if self.unit.w != self.omega:
            return None
        pm, times, values, breaks, starts, sources = self._table_arrays()
        status = piece_tables(times, values, float(self.t0), float(t0),
                              np.ascontiguousarray(position, dtype=float),
                              np.ascontiguousarray(velocity, dtype=float), pm.consts, breaks,
                              starts, sources)
        return (sources, breaks, starts, pm, float(self.t0)) if status == Status.OK else None

    def _superposition(self, t: np.ndarray, t0: float | None = None,
                       position: np.ndarray | None = None,
                       velocity: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The closed form summed over all transitions.

        That is :func:`~bipedplan_ros.fast.pieces.superposition`: the reference of the per-piece
        form and its fallback for overlapping transitions.
        """
        scalar = t.ndim == 0
        out = superposition(self.unit, np.atleast_1d(t), self.transition_times,
                            self.zmp_values, self.t0 if t0 is None else t0,
                            self.position if position is None else position,
                            self.velocity if velocity is None else velocity)
        return {k: v[0] for k, v in out.items()} if scalar else out
