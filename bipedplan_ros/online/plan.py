# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""A planned CoM/ZMP trajectory in both horizontal axes, evaluated in closed form."""

from __future__ import annotations

import math
from dataclasses import InitVar, dataclass, field
from typing import Any, Callable

import numpy as np

from ..fast import kernels
from ..core.basis import ArrayLike, PiecewisePolynomial, cubic_basis, step_basis
from ..core.footsteps import Footstep
from ..core.lip import LipTrajectory


class UnitTransition:
    r"""The unit ZMP transition (step, or the cubic of Fig. 1 over ``window``) and its exact
    LIP integrals, vectorised over any array of relative times ``s = t - tau``.

    ``value(s)``; ``x_u_star(s)`` = :math:`\omega\int_s^\infty e^{-\omega(r-s)}u(r)dr`;
    ``filtered(s)`` = :math:`\omega\int_{-\infty}^s e^{-\omega(s-r)}u(r)dr`.
    """

    def __init__(self, window: float, omega: float) -> None:
        self.d = float(window)
        self.w = float(omega)
        self._pieces: _PieceMap | None = None
        if self.d > 0.0:
            w, d = self.w, self.d
            ud, u1d, u2d, u3d = self._derivs(np.array(d))
            self._qm_d = ud + u1d / w + u2d / w**2 + u3d / w**3
            u0, u10, u20, u30 = self._derivs(np.array(0.0))
            self._qp0 = u0 - u10 / w + u20 / w**2 - u30 / w**3
            self._kappa = float(self._xu_inside(np.array([0.0]))[0])
            self._f_end = float(self._filt_inside(np.array([self.d]))[0])
            self._gap = float(1.0 - self._qm_d)
        else:
            self._kappa, self._f_end, self._gap = 1.0, 0.0, 0.0

    def _derivs(self, s: np.ndarray):
        d = self.d
        u = (3.0 - 2.0 * s / d) * s * s / d**2
        u1 = 6.0 * s / d**2 - 6.0 * s * s / d**3
        u2 = 6.0 / d**2 - 12.0 * s / d**3
        u3 = -12.0 / d**3
        return u, u1, u2, u3

    def _xu_inside(self, s: np.ndarray) -> np.ndarray:
        w, d = self.w, self.d
        u, u1, u2, u3 = self._derivs(s)
        qm = u + u1 / w + u2 / w**2 + u3 / w**3
        return qm + np.exp(-w * (d - s)) * (1.0 - self._qm_d)

    def _filt_inside(self, s: np.ndarray) -> np.ndarray:
        w = self.w
        u, u1, u2, u3 = self._derivs(s)
        qp = u - u1 / w + u2 / w**2 - u3 / w**3
        return qp - np.exp(-w * s) * self._qp0

    def value(self, s: np.ndarray) -> np.ndarray:
        if self.d <= 0.0:
            return (s >= 0.0).astype(float)
        c = np.clip(s / self.d, 0.0, 1.0)
        return c * c * (3.0 - 2.0 * c)

    def x_u_star(self, s: np.ndarray) -> np.ndarray:
        w = self.w
        before = self._kappa * np.exp(w * np.minimum(s, 0.0))
        if self.d <= 0.0:
            return np.where(s < 0.0, before, 1.0)
        inside = self._xu_inside(np.clip(s, 0.0, self.d))
        return np.where(s < 0.0, before, np.where(s >= self.d, 1.0, inside))

    def boundedness_weights(self, t: float, times: np.ndarray) -> np.ndarray:
        r"""psi_k = X_k - X_{k+1} (X_0 = 1, X_{K+1} = 0) with X_k = ``x_u_star(t -
        times[k])``: :math:`x_u^*(t) = \sum_k \psi_k v_k` for a ZMP moving onto the targets
        v_1..v_K at ``times`` from v_0 (compiled: a replan's handful of transitions,
        where numpy's per-call cost would dominate). ``times`` (K,) float64."""
        psi = np.empty(times.shape[0] + 1)
        kernels.boundedness_weights(float(t), times, self.w, self.d, self._kappa, self._gap,
                                    psi)
        return psi

    def all(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``value``, ``x_u_star`` and ``filtered`` at once (one pass over ``s``)."""
        w, d = self.w, self.d
        if d <= 0.0:
            return self.value(s), self.x_u_star(s), self.filtered(s)
        c = np.clip(s, 0.0, d)
        u, u1, u2, u3 = self._derivs(c)
        value = u
        qm = u + u1 / w + u2 / w**2 + u3 / w**3
        qp = u - u1 / w + u2 / w**2 - u3 / w**3
        xu_in = qm + np.exp(-w * (d - c)) * (1.0 - self._qm_d)
        f_in = qp - np.exp(-w * c) * self._qp0
        before = s < 0.0
        after = s >= d
        xu = np.where(before, self._kappa * np.exp(w * np.minimum(s, 0.0)),
                      np.where(after, 1.0, xu_in))
        f_after = 1.0 + np.exp(-w * np.maximum(s - d, 0.0)) * (self._f_end - 1.0)
        filt = np.where(s <= 0.0, 0.0, np.where(after, f_after, f_in))
        return value, xu, filt

    def filtered(self, s: np.ndarray) -> np.ndarray:
        w = self.w
        if self.d <= 0.0:
            return np.where(s > 0.0, 1.0 - np.exp(-w * np.maximum(s, 0.0)), 0.0)
        inside = self._filt_inside(np.clip(s, 0.0, self.d))
        after = 1.0 + np.exp(-w * np.maximum(s - self.d, 0.0)) * (self._f_end - 1.0)
        return np.where(s <= 0.0, 0.0, np.where(s >= self.d, after, inside))

    @property
    def pieces(self) -> _PieceMap:
        """Constants of the per-piece evaluation (:class:`_PieceMap`), built on first use."""
        if self._pieces is None:
            self._pieces = _PieceMap(self)
        return self._pieces


class _PieceMap:
    r"""Constants of the per-piece closed form of :meth:`Plan.evaluate`, for one unit.

    With non-overlapping transitions, time splits into pieces at the breaks (every
    :math:`\tau_k`, and every :math:`\tau_k + d` for the cubic). On a piece the ZMP is
    :math:`V + J_w u(c)` (:math:`c` the time since the piece began, :math:`J_w` the jump
    under way, 0 between transitions) and the LIP solution from the plan's state is

    .. math::

        x_u = V + J_w q_u(c) + \alpha E,\qquad x_s = V + J_w q_s(c) + \beta / E,\qquad
        E = e^{\omega (t - t_0)},

    :math:`q_{u,s} = u \pm u'/\omega + u''/\omega^2 \pm u'''/\omega^3`. :math:`\alpha` sums
    the transitions still to come, :math:`\kappa e_k J_k` with
    :math:`e_k = e^{-\omega(\tau_k - t_0)}`, and the running window's tail
    :math:`(1 - q_u(d)) e^{-\omega d} e_k J_k`; :math:`\beta` the completed windows'
    :math:`(F(d) - 1) e^{\omega d} h_k J_k` (``filtered``, :math:`h_k = 1/e_k`) and the running
    one's :math:`-q_s(0) h_k J_k`; both also hold the state's share, constant over the pieces.
    :func:`~bipedplan_ros.fast.kernels.piece_tables` makes the four sources of every piece (V,
    J_w, beta, alpha) and :func:`~bipedplan_ros.fast.kernels.evaluate_pieces` the samples: ZMP,
    CoM :math:`(x_u + x_s)/2`, CoM velocity :math:`\omega (x_u - x_s)/2` and capture point.
    Here: the constants, with ``u``, ``q_u`` and ``q_s`` as ascending coefficients in c, in
    one array for the kernels (``consts``, layout in :mod:`.kernels`).
    """

    def __init__(self, unit: UnitTransition) -> None:
        w, d = unit.w, unit.d
        self.d = d
        if d > 0.0:
            u = [0.0, 0.0, 3.0 / d**2, -2.0 / d**3]      # ascending powers of c
            u1 = [0.0, 6.0 / d**2, -6.0 / d**3, 0.0]
            u2 = [6.0 / d**2, -12.0 / d**3, 0.0, 0.0]
            u3 = [-12.0 / d**3, 0.0, 0.0, 0.0]
            even = [a + b / w**2 for a, b in zip(u, u2)]           # (q_u + q_s) / 2
            odd = [a / w + b / w**3 for a, b in zip(u1, u3)]       # (q_u - q_s) / 2
            q_u = [a + b for a, b in zip(even, odd)]
            q_s = [a - b for a, b in zip(even, odd)]
            self.tail = (1.0 - unit._qm_d) * math.exp(-w * d)
            self.settle = (unit._f_end - 1.0) * math.exp(w * d)
            self.qs0 = unit._qp0
            self.n_steps = 2                             # breaks per transition
        else:
            u = q_u = q_s = [0.0] * 4                    # (the step's J_w is always 0)
            self.tail = self.qs0 = 0.0
            self.settle = -1.0                           # F(s) = 1 - e^{-w s}
            self.n_steps = 1
        self.kappa = unit._kappa
        self.consts = np.zeros(kernels.N_CONSTANTS)
        self.consts[:6] = w, d, self.kappa, self.tail, self.settle, self.qs0
        self.consts[kernels.U_C:kernels.U_C + 4] = u
        self.consts[kernels.Q_U:kernels.Q_U + 4] = q_u
        self.consts[kernels.Q_S:kernels.Q_S + 4] = q_s
        self.consts[kernels.GAP] = unit._gap

    def buffers(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Empty (breaks, piece starts, sources) of the tables of ``k`` transitions
        (:func:`~bipedplan_ros.fast.kernels.piece_tables`)."""
        n = self.n_steps * k
        return np.empty(n), np.empty(n + 1 if self.n_steps == 2 else 0), np.empty((2, 4, n + 1))


def zmp_polynomial(start: float, times: np.ndarray, targets: np.ndarray,
                   window: float) -> PiecewisePolynomial:
    """ZMP along one axis: ``start``, then moving to ``targets[k]`` from ``times[k]``.

    Each move is a Heaviside step (``window == 0``) or the cubic of Fig. 1 over
    ``[times[k], times[k] + window]``; moves must not overlap.
    """
    if times.size == 0:
        return PiecewisePolynomial.constant(start)
    values = np.concatenate([[start], targets])
    if window <= 0.0:
        if np.any(np.diff(times) <= 0.0):
            return _summed_transitions(start, times, np.diff(values), 0.0)
        return PiecewisePolynomial(times, values[1:, None], before=start)
    if np.any(times[1:] <= times[:-1] + window):
        # Touching or overlapping moves: superpose the unit transitions.
        return _summed_transitions(start, times, np.diff(values), window)
    k = times.size
    breaks = np.empty(2 * k)
    breaks[0::2] = times
    breaks[1::2] = times + window
    coeffs = np.zeros((2 * k, 4))
    jump = np.diff(values)
    coeffs[0::2, 0] = values[:-1]
    coeffs[0::2, 2] = 3.0 * jump / window**2
    coeffs[0::2, 3] = -2.0 * jump / window**3
    coeffs[1::2, 0] = values[1:]
    return PiecewisePolynomial(breaks, coeffs, before=start)


def _summed_transitions(start: float, times: np.ndarray, jumps: np.ndarray,
                        window: float) -> PiecewisePolynomial:
    """``start + sum_k jumps[k] u(t - times[k])`` through the general algebra."""
    total = PiecewisePolynomial.constant(start, at=float(times[0]))
    for tk, jump in zip(times, jumps):
        unit = step_basis(tk) if window <= 0.0 else cubic_basis(tk, tk + window)
        total = total + unit * float(jump)
    return total


TABLE_EXPONENT = 600.0  # largest omega |tau_k - t0| for the per-piece tables (e^600 ~ 1e260)
_EXP_CLIP = 700.0       # omega |t - t0| at which the growing exponential is capped


class _Footsteps:
    """The ``footsteps`` field of :class:`Plan`: a list of :class:`Footstep`, or None for
    "made from the footstep arrays (``_feet``, ``_sides``) when first read" (a replan's
    plan is mostly sampled, its records rarely read)."""

    def __get__(self, plan: Any, owner: Any = None) -> Any:
        if plan is None:
            raise AttributeError('footsteps')       # (no default: a required field)
        steps = plan.__dict__['_footsteps']
        if steps is None:
            xy, yaws, times = plan._feet
            steps = [Footstep(p, y, side, t) for p, y, side, t in
                     zip(xy, yaws.tolist(), plan._sides, times.tolist())]
            plan.__dict__['_footsteps'] = steps
        return steps

    def __set__(self, plan: Any, steps: Any) -> None:
        plan.__dict__['_footsteps'] = steps


@dataclass
class Plan:
    """A plan from one measured state: ZMP, CoM and capture point on the horizon.

    ``zmp``, ``com``, ``com_velocity`` and ``dcm`` take an array of N absolute times [s]
    and return (N, 2) arrays (x, y) [m] or [m/s] in the world frame.
    """

    t0: float                       # [s] time of the measured state
    omega: float                    # [1/s]
    position: np.ndarray            # [m] measured CoM (2,)
    velocity: np.ndarray            # [m/s] measured CoM velocity (2,)
    zmp_x: PiecewisePolynomial | None
    zmp_y: PiecewisePolynomial | None
    footsteps: list[Footstep] = _Footsteps()  # footholds still to touch down, in order
    stance: list[Footstep]          # feet on the ground at t0
    capturable: bool                # boundedness (4) holds within the limits
    step_lengths: np.ndarray        # [m] planned foothold increments (n, 2), step frames
    horizon_end: float              # [s] time after which the ZMP is constant
    solve_time: float = 0.0         # [s] CPU time of the replan
    timing_adapted: bool = False    # the next touchdown was moved earlier (eq. (13))
    equivalent_zmp_x: PiecewisePolynomial | None = None  # body-CoM ZMP (23) when compensating
    equivalent_zmp_y: PiecewisePolynomial | None = None
    transition_times: np.ndarray | None = None  # [s] start of every ZMP transition (K,)
    zmp_values: np.ndarray | None = None        # [m] ZMP before and after each (K+1, 2)
    unit: UnitTransition | None = None
    # Caches of what the fields above give (not copied by dataclasses.replace).
    _traj: tuple[LipTrajectory, LipTrajectory] | None = field(default=None, repr=False,
                                                              init=False, compare=False)
    _cache: tuple[Any, dict] | None = field(default=None, repr=False, init=False,
                                            compare=False)
    _pieces: tuple | bool | None = field(default=None, repr=False, init=False, compare=False)
    # What a person reads (diagnostics, the replan service) is made on first use:
    # ``_summary() -> (margin, message)`` when they are not given; ``_feet``, the
    # footstep arrays, when the planner has them (a copy with other footsteps must pass
    # ``_feet=None``); ``footsteps=None`` with ``_feet`` and ``_sides``: the Footstep
    # records are made from the arrays when first read.
    _summary: Callable[[], tuple[float, str]] | None = field(default=None, repr=False,
                                                             compare=False)
    _feet: tuple[np.ndarray, np.ndarray, np.ndarray] | None = field(default=None, repr=False,
                                                                     compare=False)
    _sides: tuple[str, ...] | None = field(default=None, repr=False, compare=False)
    margin: InitVar[float | None] = None   # [m] spare capture-point capacity (< 0: shortfall)
    message: InitVar[str | None] = None    # the step lengths, or why not capturable

    def __post_init__(self, margin: float | None, message: str | None) -> None:
        self._margin_value = margin
        self._message_value = message

    def _summarise(self) -> None:
        margin, message = self._summary() if self._summary is not None else (math.nan, '')
        if self._margin_value is None:
            self._margin_value = margin
        if self._message_value is None:
            self._message_value = message

    def footstep_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The footholds still to touch down as arrays: positions (K, 2) [m], yaws (K,)
        [rad], touchdown times (K,) [s]."""
        if self._feet is None:
            steps = self.footsteps
            self._feet = (np.array([s.position for s in steps], dtype=float).reshape(-1, 2),
                          np.array([s.yaw for s in steps], dtype=float),
                          np.array([s.touchdown_time for s in steps], dtype=float))
        return self._feet

    def footstep_sides(self) -> tuple[str, ...]:
        """The sides ('left', 'right') of the footholds still to touch down."""
        if self._sides is None:
            self._sides = tuple(s.side for s in self.footsteps)
        return self._sides

    def evaluate(self, t: ArrayLike) -> dict[str, np.ndarray]:
        """ZMP, CoM, CoM velocity and capture point at times ``t >= t0``, all at once.

        Closed form from the transition structure (no piecewise-polynomial recursion),
        equal to the general core (:meth:`_general`) to rounding.

        Returns:
            dict with keys ``zmp``, ``com``, ``com_velocity``, ``dcm``, each (N, 2).
        """
        cache = self._cache
        if cache is not None and cache[0] is t:
            return cache[1]
        tables = self._pieces
        if tables and type(t) is np.ndarray and t.ndim == 1 and self.equivalent_zmp_x is None:
            # (The usual case, tables made with the plan: straight to the kernel.)
            out = self._on_pieces(t, tables)
            self._cache = (t, out)
            return out
        arr = np.asarray(t, dtype=float)
        if not self._fast:
            out = {'zmp': self._general('zmp', arr), 'com': self._general('com', arr),
                   'com_velocity': self._general('com_velocity', arr),
                   'dcm': self._general('dcm', arr)}
        else:
            out = self._closed_form(arr)
        self._cache = (t, out)
        return out

    @property
    def _fast(self) -> bool:
        return self.unit is not None and self.equivalent_zmp_x is None

    def _general(self, what: str, t: np.ndarray) -> np.ndarray:
        """Evaluation through the general core (piecewise polynomials, LipTrajectory)."""
        if what == 'zmp':
            zx, zy = self.zmp_polynomials()
            return np.stack([zx(t), zy(t)], axis=-1)
        tx, ty = self._trajectories()
        fn = {'com': 'com', 'com_velocity': 'com_velocity', 'dcm': 'x_u'}[what]
        return np.stack([getattr(tx, fn)(t), getattr(ty, fn)(t)], axis=-1)

    def propagate(self, t0: float, position: ArrayLike, velocity: ArrayLike,
                  t: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact LIP state at ``t`` from any state at ``t0`` under this plan's ZMP.

        What a robot whose ZMP follows the plan does, from wherever it really is.
        Returns (position (2,) [m], velocity (2,) [m/s]).
        """
        pos = np.asarray(position, dtype=float)
        vel = np.asarray(velocity, dtype=float)
        if not self._fast:
            zx, zy = self.zmp_polynomials()
            px = self.equivalent_zmp_x or zx
            py = self.equivalent_zmp_y or zy
            tx = LipTrajectory(self.omega, px, t0, pos[0], vel[0])
            ty = LipTrajectory(self.omega, py, t0, pos[1], vel[1])
            return (np.array([float(tx.com(t)), float(ty.com(t))]),
                    np.array([float(tx.com_velocity(t)), float(ty.com_velocity(t))]))
        out = self._closed_form(np.array([float(t)]), t0, pos, vel)
        return out['com'][0], out['com_velocity'][0]

    def _closed_form(self, t: np.ndarray, t0: float | None = None,
                     position: np.ndarray | None = None,
                     velocity: np.ndarray | None = None) -> dict[str, np.ndarray]:
        r"""ZMP, CoM, CoM velocity and capture point at ``t`` from the plan's state, or from
        ``(position, velocity)`` at ``t0``: per piece (:class:`_PieceMap`) when the
        transitions do not overlap, else :meth:`_closed_form_reference`.

        One compiled pass over the samples (:func:`~bipedplan_ros.fast.kernels.evaluate_pieces`):
        its piece, the time c since the piece began, :math:`E = e^{\omega (t - t_0)}`.
        """
        if t.ndim != 1:
            if t.ndim == 0:
                return {k: v[0] for k, v in
                        self._closed_form(t[None], t0, position, velocity).items()}
            return self._closed_form_reference(t, t0, position, velocity)
        tables = self._pieces
        if tables is False:
            return self._closed_form_reference(t, t0, position, velocity)
        if t0 is not None:
            tables = self._piece_tables(float(t0), position, velocity)
            if tables is None:
                return self._closed_form_reference(t, t0, position, velocity)
        elif tables is None:
            return self._first_evaluation(t)
        return self._on_pieces(t, tables)

    def _on_pieces(self, t: np.ndarray, tables: tuple) -> dict[str, np.ndarray]:
        """The samples ``t`` (N,) on the piece tables ``tables``."""
        sources, breaks, starts, pm = tables
        out = np.empty((4, t.shape[0], 2))
        try:
            kernels.evaluate_pieces(t, breaks, starts, float(self.t0), _EXP_CLIP, pm.consts,
                                    sources, out)
        except TypeError:                 # (not contiguous float64: converted first)
            kernels.evaluate_pieces(np.ascontiguousarray(t, dtype=float), breaks, starts,
                                    float(self.t0), _EXP_CLIP, pm.consts, sources, out)
        return {'zmp': out[0], 'com': out[1], 'com_velocity': out[2], 'dcm': out[3]}

    def _table_arrays(self) -> tuple:
        """(unit constants, transition times, ZMP values, piece tables' buffers) for the
        kernels."""
        pm = self.unit.pieces
        times = np.ascontiguousarray(self.transition_times, dtype=float)
        return (pm, times, np.ascontiguousarray(self.zmp_values, dtype=float),
                *pm.buffers(len(times)))

    def _first_evaluation(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """The tables of the plan's own state and the samples ``t``, in one kernel call."""
        if self.unit.w != self.omega:
            self._pieces = False
            return self._closed_form_reference(t)
        pm, times, values, breaks, starts, sources = self._table_arrays()
        out = np.empty((4, len(t), 2))
        status = kernels.tables_and_evaluate(
            np.ascontiguousarray(t), times, values, float(self.t0),
            np.ascontiguousarray(self.position, dtype=float),
            np.ascontiguousarray(self.velocity, dtype=float), pm.consts, TABLE_EXPONENT,
            _EXP_CLIP, breaks, starts, sources, out)
        if status != kernels.OK:
            self._pieces = False
            return self._closed_form_reference(t)
        self._pieces = (sources, breaks, starts, pm)
        return {'zmp': out[0], 'com': out[1], 'com_velocity': out[2], 'dcm': out[3]}

    def _piece_tables(self, t0: float, position: Any, velocity: Any) -> tuple | None:
        r"""The per-piece tables of the solution through ``(position, velocity)`` at
        ``t0`` (:func:`~bipedplan_ros.fast.kernels.piece_tables`; those of the plan's own state
        come with its first evaluation): (sources, breaks, piece starts (empty for the
        step), the :class:`_PieceMap`). None when the transitions overlap
        (:meth:`_closed_form_reference` then) or lie so far from ``t0`` that
        :math:`e^{\pm\omega(\tau_k - t_0)}` would not be exact."""
        if self.unit.w != self.omega:
            return None
        pm, times, values, breaks, starts, sources = self._table_arrays()
        status = kernels.piece_tables(
            times, values, float(self.t0), float(t0),
            np.ascontiguousarray(position, dtype=float),
            np.ascontiguousarray(velocity, dtype=float), pm.consts, TABLE_EXPONENT, breaks,
            starts, sources)
        return (sources, breaks, starts, pm) if status == kernels.OK else None

    def _closed_form_reference(self, t: np.ndarray, t0: float | None = None,
                               position: np.ndarray | None = None,
                               velocity: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The closed form as a superposition over all transitions, (N, K) at once: the
        reference of the per-piece form and its fallback for overlapping transitions."""
        scalar = t.ndim == 0
        t = np.atleast_1d(t)
        w = self.omega
        t0 = self.t0 if t0 is None else t0
        position = self.position if position is None else position
        velocity = self.velocity if velocity is None else velocity
        v0 = self.zmp_values[0]
        jumps = np.diff(self.zmp_values, axis=0)            # (K, 2)
        rel = t[:, None] - self.transition_times[None, :]   # (N, K)
        rel0 = t0 - self.transition_times
        u = self.unit
        val, xus, filt = u.all(rel)
        _, xus0, filt0 = u.all(rel0)
        zmp = v0 + val @ jumps
        xu_star = v0 + xus @ jumps
        xu_star0 = v0 + xus0 @ jumps
        decay = np.exp(-w * (t - t0))[:, None]
        x_u0 = position + velocity / w
        x_s0 = position - velocity / w
        x_u = xu_star + (x_u0 - xu_star0) / decay
        x_s = (decay * x_s0 + v0 * (1.0 - decay)
               + (filt - decay * filt0[None, :]) @ jumps)
        out = {'zmp': zmp, 'com': 0.5 * (x_u + x_s), 'com_velocity': 0.5 * w * (x_u - x_s),
               'dcm': x_u}
        if scalar:
            out = {k: v[0] for k, v in out.items()}
        return out

    def zmp_polynomials(self) -> tuple[PiecewisePolynomial, PiecewisePolynomial]:
        """The desired ZMP per axis as piecewise polynomials (built on first use)."""
        if self.zmp_x is None:
            window = self.unit.d
            start = self.zmp_values[0]
            rest = self.zmp_values[1:]
            self.zmp_x = zmp_polynomial(float(start[0]), self.transition_times, rest[:, 0],
                                        window)
            self.zmp_y = zmp_polynomial(float(start[1]), self.transition_times, rest[:, 1],
                                        window)
        return self.zmp_x, self.zmp_y

    def _trajectories(self) -> tuple[LipTrajectory, LipTrajectory]:
        if self._traj is None:
            zx, zy = self.zmp_polynomials()
            px = self.equivalent_zmp_x or zx
            py = self.equivalent_zmp_y or zy
            self._traj = (
                LipTrajectory(self.omega, px, self.t0, self.position[0], self.velocity[0]),
                LipTrajectory(self.omega, py, self.t0, self.position[1], self.velocity[1]))
        return self._traj

    @property
    def walking(self) -> bool:
        """Steps remain to be taken."""
        return bool(self.footsteps)

    @property
    def boundedness_error(self) -> np.ndarray:
        """x_u(t0) - x_u*(t0; zmp) per axis [m]; zero when the CoM stays bounded."""
        tx, ty = self._trajectories()
        return np.array([tx.boundedness_error, ty.boundedness_error])

    def sample_times(self, period: float, settle: float = 0.5) -> np.ndarray:
        """Times from t0 to ``settle`` s after the last ZMP change, ``period`` apart [s]."""
        return self.t0 + period * np.arange(self.sample_count(period, settle))

    def sample_count(self, period: float, settle: float = 0.5) -> int:
        """How many :meth:`sample_times` there are."""
        end = max(self.horizon_end + settle, self.t0 + period)
        return int(math.floor((end - self.t0) / period + 1e-9)) + 1

    def zmp(self, t: ArrayLike) -> np.ndarray:
        """Desired (total) ZMP at times ``t`` [m], shape (N, 2)."""
        return self.evaluate(t)['zmp']

    def equivalent_zmp(self, t: ArrayLike) -> np.ndarray:
        """ZMP that drives the body CoM (eq. (23)); the total ZMP without compensation."""
        if self.equivalent_zmp_x is None:
            return self.zmp(t)
        t = np.asarray(t, dtype=float)
        return np.stack([self.equivalent_zmp_x(t), self.equivalent_zmp_y(t)], axis=-1)

    def com(self, t: ArrayLike) -> np.ndarray:
        """Desired CoM position at times ``t >= t0`` [m], shape (N, 2)."""
        return self.evaluate(t)['com']

    def com_velocity(self, t: ArrayLike) -> np.ndarray:
        """Desired CoM velocity at times ``t >= t0`` [m/s], shape (N, 2)."""
        return self.evaluate(t)['com_velocity']

    def dcm(self, t: ArrayLike) -> np.ndarray:
        """Desired capture point x_u = x_c + v_c/omega at times ``t >= t0`` [m], (N, 2)."""
        return self.evaluate(t)['dcm']


def _plan_margin(self: Plan) -> float:
    if self._margin_value is None:
        self._summarise()
    return self._margin_value


def _plan_message(self: Plan) -> str:
    if self._message_value is None:
        self._summarise()
    return self._message_value


# (Properties set after the dataclass is made, so that ``margin=`` and ``message=`` stay
# constructor keywords.)
Plan.margin = property(_plan_margin, doc='[m] spare capture-point capacity (< 0: shortfall)')
Plan.message = property(_plan_message, doc='The step lengths, or why the plan is not '
                                           'capturable.')
