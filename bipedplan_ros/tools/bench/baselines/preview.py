# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Kajita's ZMP preview control (ICRA 2003) on the cart-table model.

State :math:`x_k = (c, \dot c, \ddot c)` per axis, jerk input :math:`u_k`, ZMP output
:math:`p_k = c_k - (z_c / g)\,\ddot c_k`. The servo system augments the state with the
tracking error; its LQ gains come from the discrete algebraic Riccati equation

.. math:: P = \tilde A^T P \tilde A - \tilde A^T P \tilde B (R + \tilde B^T P \tilde B)^{-1}
          \tilde B^T P \tilde A + Q,

and the control law is :math:`u_k = -G_i \sum_{j \le k} e_j - G_x x_k - \sum_{j=1}^{N_L}
G_d(j)\, p^{ref}_{k+j}`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ....core.constants import GRAVITY


@dataclass
class PreviewGains:
    """Gains of the preview servo for one sampling period and preview length."""

    dt: float              # [s] sampling period
    com_height: float      # [m]
    gravity: float         # [m/s^2]
    g_i: float             # integral gain
    g_x: np.ndarray        # state feedback gain (3,)
    g_d: np.ndarray        # preview gains (N_L,), for p_ref(k+1) .. p_ref(k+N_L)
    a: np.ndarray          # cart-table transition (3, 3)
    b: np.ndarray          # input column (3,)
    c: np.ndarray          # ZMP output row (3,)


def preview_gains(dt: float = 0.005, preview: float = 1.6, com_height: float = 0.8,
                  gravity: float = GRAVITY, q_e: float = 1.0, r: float = 1e-6) -> PreviewGains:
    """Preview gains from scipy's discrete Riccati solver (Katayama's augmented system).

    Args:
        dt: Sampling period [s].
        preview: Preview horizon [s]; ``round(preview / dt)`` future references are used.
        com_height: Constant CoM height z_c [m].
        gravity: [m/s^2].
        q_e: Weight of the ZMP tracking error.
        r: Weight of the jerk.
    """
    from scipy.linalg import solve_discrete_are

    a = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt ** 3 / 6.0, dt * dt / 2.0, dt])
    c = np.array([1.0, 0.0, -com_height / gravity])
    # Augmented state (sum of errors, x): e_{k+1} = e_k + c A dx + c B du.
    at = np.zeros((4, 4))
    at[0, 0] = 1.0
    at[0, 1:] = c @ a
    at[1:, 1:] = a
    bt = np.concatenate([[c @ b], b]).reshape(4, 1)
    qt = np.zeros((4, 4))
    qt[0, 0] = q_e
    p = solve_discrete_are(at, bt, qt, np.array([[r]]))
    s = (r + bt.T @ p @ bt).item()
    k = (bt.T @ p @ at).ravel() / s
    g_i, g_x = k[0], k[1:]
    n_l = int(round(preview / dt))
    closed = at - bt @ k.reshape(1, 4)
    it = np.array([1.0, 0.0, 0.0, 0.0])
    g_d = np.empty(n_l)
    x_vec = -closed.T @ p @ it
    g_d[0] = -g_i
    for j in range(1, n_l):
        g_d[j] = (bt.T @ x_vec).item() / s
        x_vec = closed.T @ x_vec
    return PreviewGains(dt, com_height, gravity, g_i, g_x, g_d, a, b, c)


class PreviewController:
    """One axis of the preview servo: :meth:`step` takes the state and the previewed ZMP.

    The servo's own integrator is driven by the ZMP actually applied, so a saturated ZMP
    (the support's edge) winds it up the way it does on a robot.
    """

    def __init__(self, gains: PreviewGains) -> None:
        self.gains = gains
        self.error_sum = 0.0

    def jerk(self, state: np.ndarray, zmp: float, reference: np.ndarray) -> float:
        """Jerk [m/s^3] for the state ``(c, dc, ddc)`` and applied ZMP ``zmp`` [m].

        Args:
            state: (3,) CoM position, velocity, acceleration.
            zmp: ZMP at this sample [m].
            reference: (N_L + 1,) reference ZMP at samples k .. k + N_L [m].
        """
        g = self.gains
        self.error_sum += zmp - reference[0]
        return float(-g.g_i * self.error_sum - g.g_x @ state - g.g_d @ reference[1:])


def track(gains: PreviewGains, reference: np.ndarray, lower: np.ndarray | None = None,
          upper: np.ndarray | None = None, x0: np.ndarray | None = None,
          pushes: dict[int, float] | None = None) -> dict[str, np.ndarray]:
    r"""Run the servo in closed loop with an ideal LIP robot, the reference sampled every dt.

    Each cycle the servo's jerk gives the cart-table's ZMP at the next sample; the robot
    holds that ZMP over the cycle (clipped into ``[lower, upper]`` when given: it cannot
    push outside its support) and moves as the exact LIP; the servo then sees the robot's
    CoM, velocity and the acceleration :math:`\omega^2 (c - p)` of the applied ZMP.
    ``pushes`` maps sample indices to impulsive velocity changes [m/s].

    Returns:
        dict with ``com``, ``velocity``, ``zmp`` (applied), sampled like the reference minus
        the preview tail (length ``len(reference) - N_L``).
    """
    g = gains
    n_l = g.g_d.size
    n = reference.size - n_l
    ctl = PreviewController(g)
    state = np.zeros(3) if x0 is None else np.array(x0, dtype=float)
    w2 = g.gravity / g.com_height
    w = np.sqrt(w2)
    ch, sh = np.cosh(w * g.dt), np.sinh(w * g.dt)
    com = np.empty(n)
    vel = np.empty(n)
    zmp = np.empty(n)
    pushes = pushes or {}
    p = float(g.c @ state)
    for k in range(n):
        if k in pushes:
            state[1] += pushes[k]
        com[k], vel[k], zmp[k] = state[0], state[1], p
        u = ctl.jerk(state, p, reference[k:k + n_l + 1])
        p = float(g.c @ (g.a @ state + g.b * u))
        if lower is not None:
            p = min(max(p, lower[k + 1]), upper[k + 1])
        d = state[0] - p
        c_next = p + ch * d + sh * state[1] / w
        v_next = w * sh * d + ch * state[1]
        state = np.array([c_next, v_next, w2 * (c_next - p)])
    return {'com': com, 'velocity': vel, 'zmp': zmp}
