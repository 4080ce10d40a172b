# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The one table of ``bipedplan bench`` and its summary, from the raw figures of a run.

:func:`table_rows` turns the result of :func:`..cli.run` into (measure, method, settings,
figure, ratio) rows, one helper per measure; :func:`render` makes them Markdown;
:func:`summary` says which targets were met.
"""

from __future__ import annotations

import math
from typing import Any

from .node_loop import loop_rows
from .settings import MAX_STEP, MIN_STEP_DURATION, REST_SPEED, STEP_DURATION
from ...core.constants import FOOT_LENGTH

Row = tuple[str, str, str, str, str]


def _fmt(value: float | None, digits: int = 3) -> str:
    """``value`` to ``digits`` significant digits, ``n/a`` when missing or not finite."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return 'n/a'
    return f'{value:.{digits}g}'


def _timing_rows(timing: dict[str, Any]) -> list[Row]:
    """Measure 1: bipedplan's rows, then each baseline's with its ratio to bipedplan."""
    rows: list[Row] = []
    ref = timing.get('bipedplan', {}).get('median_ms', math.nan)
    for key, label in (('bipedplan', 'bipedplan Planner.replan+evaluate'),
                       ('bipedplan_step', 'bipedplan (step basis)')):
        r = timing.get(key)
        if r:
            rows.append(('1 CPU/replan', label, r['settings'],
                         f'{_fmt(r["median_ms"])} ms (p99 {_fmt(r["p99_ms"])}); replan '
                         f'{_fmt(r["replan_only"]["median_ms"])} + evaluate '
                         f'{_fmt(r["evaluate_only"]["median_ms"])}',
                         f'{r["median_ms"] / ref:.2f}x' if key != 'bipedplan' else '1x'))
    for key, r in timing.items():
        if key in ('bipedplan', 'bipedplan_step') or not isinstance(r, dict):
            continue
        if 'error' in r:
            rows.append(('1 CPU/replan', key, '', 'not measured: ' + r['error'][:60], ''))
            continue
        ratio = r['median_ms'] / ref if ref and math.isfinite(ref) else math.nan
        figure = f'{_fmt(r["median_ms"])} ms (p99 {_fmt(r["p99_ms"])})'
        text = f'{ratio:.2f}x bipedplan'
        if 'solver_call' in r:
            sc = r['solver_call']['median_ms']
            figure += f'; QP solver call alone {_fmt(sc)} ms'
            text += f' ({sc / ref:.2f}x solver alone)'
        rows.append(('1 CPU/replan', key, r['settings'], figure, text))
    return rows


def _fixed_foothold_push_rows(row: dict[str, Any], phase: str, period_ms: float) -> list[Row]:
    """Measure 2, the baselines at one phase: each against the ankle bound and bipedplan."""
    rows: list[Row] = []
    for kind, label in (('mpc', 'LIPM MPC fixed footholds'), ('preview', 'preview control')):
        value = row.get(kind)
        if value is None:
            rows.append(('2 push dv', f'{label}, {phase}', '',
                         'not measured: ' + row.get(f'{kind}_error', '')[:50], ''))
            continue
        rows.append(('2 push dv', f'{label}, {phase}',
                     f'feet {FOOT_LENGTH:g} m long, ZMP clipped to the foot, x axis, '
                     f'{period_ms:g} ms',
                     f'{value:.3f} m/s',
                     f'{value / row["ankle"]:.3f} of ankle bound; bipedplan '
                     f'{row["bipedplan"] / value:.2f}x' if value else ''))
    return rows


def _against(value: float, others: list[float]) -> str:
    """Whether a push figure is at least every baseline's."""
    return '>= every baseline' if all(value >= o for o in others) else 'BELOW a baseline'


def _push_rows(pushes: dict[str, Any]) -> list[Row]:
    """Measure 2: per phase the analytic bounds, bipedplan (5 and 20 ms) and the baselines."""
    rows: list[Row] = []
    for row in pushes.get('phases', []):
        phase = f'phase {row["phase"]:.1f} (t1 {row["t1_s"]:.2f} s)'
        bound = row['fixed_timing']
        rows.append(('2 push dv', f'analytic bound, {phase}',
                     f'point feet, l_max {MAX_STEP:g} m, T {STEP_DURATION:g} s, in place',
                     f'{bound:.3f} m/s fixed timing; {row["timing_adapted"]:.3f} with '
                     f'T_min {MIN_STEP_DURATION:g} s; ankle {row["ankle"]:.3f}', ''))
        settings = (f'step basis, replan every {pushes["replan_period_s"] * 1e3:g} ms, '
                    f'{pushes["iterations"]} bisections, rest < {REST_SPEED:g} m/s in '
                    f'{pushes["settle_s"]:g} s, foot retargeted until it lands')
        runs = [('bipedplan', settings)]
        if 'bipedplan_20ms' in row:
            runs.append(('bipedplan_20ms', settings.replace(
                f'every {pushes["replan_period_s"] * 1e3:g} ms', 'every 20 ms')))
        if 'bipedplan_freeze' in row:
            runs.append(('bipedplan_freeze', settings.replace(
                'foot retargeted until it lands',
                f'footholds frozen {row["freeze_s"] * 1e3:g} ms before touchdown')))
        for key, text in runs:
            value = row[key]
            rows.append(('2 push dv', f'bipedplan, {phase}', text, f'{value:.3f} m/s',
                         f'{value / bound:.3f} of fixed-timing bound, '
                         f'{value / row["timing_adapted"]:.3f} of timing-adapted'))
        rows += _fixed_foothold_push_rows(row, phase, pushes['replan_period_s'] * 1e3)
    return rows


def _tracking_figure(r: dict[str, Any]) -> str:
    """Measure 3's figure of one method: the ZMP's deviation, the CoM at rest and its lag."""
    figure = f'ZMP-foothold {r["zmp_deviation_m"] * 1e3:.1f} mm'
    if 'zmp_vs_first_plan_m' in r:
        figure += (f' (vs first plan {r["zmp_vs_first_plan_m"] * 1e3:.1f} mm; first plan '
                   f'moved steps {r["first_plan_moved_m"] * 1e3:.0f} mm)')
    if 'zmp_outside_support_m' in r:
        figure += f', outside support {r["zmp_outside_support_m"] * 1e3:.1f} mm'
    figure += (f'; CoM at end {r["final_com_offset_m"] * 1e3:.2f} mm from the feet, '
               f'{r["final_speed_mps"] * 1e3:.2f} mm/s')
    if 'com_lag_s' in r:
        figure += (f'; CoM lag {r["com_lag_s"] * 1e3:.0f} ms, max gap to bounded LIP '
                   f'{r["com_vs_bounded_m"] * 1e3:.1f} mm')
    elif 'com_vs_bounded_m' in r:
        figure += f'; CoM vs bounded LIP {r["com_vs_bounded_m"] * 1e3:.2f} mm'
    return figure


def _tracking_rows(tracking: dict[str, Any]) -> list[Row]:
    """Measure 3: one row per method."""
    rows: list[Row] = []
    for key, r in tracking.items():
        if 'error' in r:
            rows.append(('3 tracking', key, '', 'not measured: ' + r['error'][:60], ''))
            continue
        rows.append(('3 tracking', key, r['settings'], _tracking_figure(r), ''))
    return rows


def _node_and_memory_rows(node: dict[str, Any], mem: dict[str, Any]) -> list[Row]:
    """Measures 4 and 5: a row per (node, rate), and the node's peak RSS."""
    rows: list[Row] = []
    if node.get('rows'):
        for r in node['rows']:
            rows.append(('4 node', f'{r["node"]} {r["rate_hz"]:.0f} Hz',
                         'node_latency.py, cross-process, ' + node['arguments'],
                         f'p50 {r["p50_ms"]:.2f} ms, p99 {r["p99_ms"]:.2f} ms',
                         f'{r["answered"]:.0%} answered'))
    else:
        rows.append(('4 node', 'latency/throughput 200/500/1000 Hz', '',
                     node.get('error', 'not measured'), ''))
    if 'peak_rss_kb' in mem:
        rows.append(('5 memory', 'planner_node VmHWM', mem['settings'] +
                     f', {mem["minutes"]:g} min',
                     f'{mem["peak_rss_kb"] / 1024:.1f} MiB peak (start '
                     f'{mem["start_rss_kb"] / 1024:.1f}, end {mem["end_rss_kb"] / 1024:.1f})',
                     f'{mem["states_sent"]} states sent'))
    else:
        rows.append(('5 memory', 'planner_node VmHWM', '', mem.get('error', 'not measured'),
                     ''))
    return rows


def table_rows(res: dict[str, Any]) -> list[Row]:
    """(measure, method, settings, figure, ratio) rows of the one table."""
    return (_timing_rows(res.get('timing', {})) + _push_rows(res.get('push', {}))
            + _tracking_rows(res.get('tracking', {}))
            + _node_and_memory_rows(res.get('node', {}), res.get('memory', {}))
            + (loop_rows(res['node_loop']) if 'node_loop' in res else []))


def render(rows: list[Row]) -> str:
    """A Markdown table."""
    head = ('measure', 'method', 'settings', 'figure', 'ratio')
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for row in rows:
        lines.append('| ' + ' | '.join(cell.replace('|', '/') for cell in row) + ' |')
    return '\n'.join(lines)


def summary(res: dict[str, Any]) -> list[str]:
    """The targets, met or not, in words."""
    lines = []
    timing = res['timing']
    ref = timing['bipedplan']['median_ms']
    qp = {k: v['median_ms'] for k, v in timing.items()
          if k not in ('bipedplan', 'bipedplan_step', 'preview control',
                       'placo update_supports') and 'median_ms' in v}
    if qp:
        name = min(qp, key=qp.get)
        ratio = qp[name] / ref
        lines.append(f'target per-replan >= 10x faster than the fastest re-planning baseline '
                     f'({name}, {qp[name]:.3g} ms): {ratio:.2f}x -> '
                     + ('met' if ratio >= 10 else f'MISSED by {10 / ratio:.1f}x'))
    if 'median_ms' in timing.get('preview control', {}):
        pv = timing['preview control']['median_ms']
        lines.append(f'preview control per cycle ({pv:.3g} ms) is a dot product with '
                     f'precomputed gains, not a re-plan: bipedplan takes {ref / pv:.0f}x as long')
    for row in res['push']['phases']:
        rel = row['bipedplan'] / row['fixed_timing']
        others = [row[k] for k in ('mpc', 'preview') if row.get(k) is not None]
        adapted = row['bipedplan'] / row['timing_adapted']
        lines.append(f'push phase {row["phase"]:.1f}: bipedplan {row["bipedplan"]:.3f} m/s = '
                     f'{rel:.3f} x fixed-timing bound, {adapted:.3f} x timing-adapted bound; '
                     + _against(row['bipedplan'], others))
        if 'bipedplan_freeze' in row:
            held = row['bipedplan_freeze']
            lines.append(f'push phase {row["phase"]:.1f}, footholds frozen '
                         f'{row["freeze_s"] * 1e3:g} ms: bipedplan {held:.3f} m/s = '
                         f'{held / row["timing_adapted"]:.3f} x timing-adapted bound; '
                         + _against(held, others))
    return lines
