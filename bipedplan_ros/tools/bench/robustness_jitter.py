# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The foothold jitter of the robustness section: how the next published foothold moves.

Not a frontier but a measure beside it: bipedplan walks the section's walk without its
push on a noisy robot while :class:`_NextFoothold` records the next foothold of every plan,
and :func:`foothold_jitter` reduces the records to how far and how fast a swing foot
following them would have to move (:func:`jitter_table` prints it under the frontier
table). Its own module because it wraps a method and reads its plans, which the sweep of
:mod:`.robustness` never does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .closed_loops import BipedplanMethod, drive, DURATION, ROBUST
from ..robot import Imperfections

JITTER_NOISE = (0.0, 0.002, 0.005)   # [m] state noise sigma of the jitter walks (10x in m/s)
FREEZE_WINDOW = 0.1                  # [s] the final window before a touchdown reported alone
#: The bipedplan configurations whose footholds :func:`foothold_jitter` follows.
JITTER_METHODS = {'bipedplan': ROBUST, 'bipedplan (no estimator)': {}}


class _NextFoothold:
    """A bipedplan method that records the next foothold of every plan.

    ``(t, x, y, touchdown)`` per state, None when no step is planned.
    """

    def __init__(self, method: BipedplanMethod) -> None:
        self.method = method
        self.seen: list[tuple[float, float, float, float] | None] = []

    def start(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        self.method.start(t, position, velocity)

    def command(self, t: float, position: np.ndarray, velocity: np.ndarray) -> Any:
        plan = self.method.command(t, position, velocity)
        xy, _, touchdowns = plan.footstep_arrays()
        self.seen.append((t, float(xy[0, 0]), float(xy[0, 1]), float(touchdowns[0]))
                         if len(xy) else None)
        return plan


def _jitter_figures(seen: list) -> tuple[list[float], list[float], list[float]]:
    """Per-state moves [m], their speeds [m/s] and each step's motion in its final window [m].

    A move is between consecutive states planning the same step: its touchdown still ahead,
    moved earlier by less than 0.25 s (timing adaptation) and never later (a walk re-planned
    from standing at every state moves its first touchdown with the time: no step yet). The
    final window's motion is the largest distance of the foothold from where it was
    FREEZE_WINDOW before the touchdown.
    """
    moves, speeds, late = [], [], []
    anchor = None                 # (touchdown, x, y) at the start of the step's final window
    worst = 0.0
    for before, after in zip(seen[:-1], seen[1:]):
        same = (before is not None and after is not None and after[0] < before[3]
                and before[3] - 0.25 < after[3] <= before[3] + 1e-9)
        if not same:
            if anchor is not None:
                late.append(worst)
            anchor, worst = None, 0.0
            continue
        t0, x0, y0, _ = before
        t1, x1, y1, td1 = after
        move = float(np.hypot(x1 - x0, y1 - y0))
        moves.append(move)
        speeds.append(move / (t1 - t0))
        if td1 - t1 <= FREEZE_WINDOW:
            if anchor is None:
                anchor = (x0, y0)
            worst = max(worst, float(np.hypot(x1 - anchor[0], y1 - anchor[1])))
    if anchor is not None:
        late.append(worst)
    return moves, speeds, late


def foothold_jitter(quick: bool) -> dict[str, Any]:
    """How the next foothold bipedplan publishes moves between states under state noise.

    The walk of the section without its push (what moves the footholds is the noise), for
    each configuration of :data:`JITTER_METHODS` and each σ of :data:`JITTER_NOISE` (seeds 1,
    2, 3; ``--quick``: 1): the RMS, 99th percentile and largest move between consecutive
    states [mm], the largest speed a swing foot would need to follow it [m/s], and the
    largest motion in a step's final FREEZE_WINDOW before touchdown [mm].
    """
    seeds = (1,) if quick else (1, 2, 3)
    out: dict[str, Any] = {}
    for label, params in JITTER_METHODS.items():
        rows = []
        for noise in JITTER_NOISE:
            moves: list[float] = []
            speeds: list[float] = []
            late: list[float] = []
            ended = []
            for seed in seeds if noise else seeds[:1]:
                recorder = _NextFoothold(BipedplanMethod(**params))
                imp = Imperfections(position_noise=noise, velocity_noise=10.0 * noise,
                                    seed=seed)
                ended.append(drive(recorder, imp, DURATION, ()).success)
                m, v, w = _jitter_figures(recorder.seen)
                moves += m
                speeds += v
                late += w
            a = np.array(moves) if moves else np.zeros(1)
            rows.append({'noise': noise, 'rms_mm': 1e3 * float(np.sqrt(np.mean(a ** 2))),
                         'p99_mm': 1e3 * float(np.percentile(a, 99)),
                         'max_mm': 1e3 * float(a.max()),
                         'max_speed': float(max(speeds, default=0.0)),
                         'final_window_mm': 1e3 * float(max(late, default=0.0)),
                         'walks_at_rest': f'{sum(ended)}/{len(ended)}'})
        out[label] = rows
    return out


def jitter_table(jitter: dict[str, Any]) -> str:
    """Markdown: the next foothold's motion per configuration and noise."""
    lines = ['| bipedplan | noise σ | per-state move RMS / p99 / max [mm] | swing speed to '
             f'follow [m/s] | motion in the last {1e3 * FREEZE_WINDOW:g} ms [mm] | at rest |',
             '|---|---|---|---|---|---|']
    for label, rows in jitter.items():
        for r in rows:
            lines.append(f"| {label} | {1e3 * r['noise']:g} mm | {r['rms_mm']:.2f} / "
                         f"{r['p99_mm']:.2f} / {r['max_mm']:.1f} | {r['max_speed']:.2f} | "
                         f"{r['final_window_mm']:.1f} | {r['walks_at_rest']} |")
    return '\n'.join(lines)
