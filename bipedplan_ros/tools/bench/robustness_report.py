# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The report of the robustness section: its Markdown table and its figure.

Both read the result of :func:`.robustness.measure_robustness` (per method, per axis of
:data:`.robustness_axes.AXES`: the frontier, the first failure beyond it and why) and
compute nothing of their own; :func:`frontier_table` appends the foothold jitter's table of
:mod:`.robustness_jitter`. Apart from the sweep so that the presentation can change without
touching what is measured (and so that matplotlib is imported only to draw).
"""

from __future__ import annotations

from typing import Any

from .robustness_axes import AXES, Axis
from .robustness_jitter import jitter_table


def _cell(axis: Axis, found: dict[str, Any]) -> str:
    """A table cell: the frontier, and the first failure beyond it."""
    if 'error' in found:
        return 'not measured'
    if found['beyond']:
        return f'≥ {axis.show(found["value"])} (whole range)'
    if found['value'] is None:
        return f'fails at ideal ({found["why"]})'
    return f'{axis.show(found["value"])} (fails at {axis.show(found["failure"])}: ' \
           f'{found["why"]})'


def frontier_table(res: dict[str, Any]) -> str:
    """Markdown: one row per axis, one column per method, and issue 13's target."""
    methods = list(res['methods'])
    lines = ['| axis | ' + ' | '.join(methods) + ' | target (bipedplan) |',
             '|---|' + '---|' * (len(methods) + 1)]
    for axis in AXES:
        cells = []
        for method in methods:
            found = res['methods'][method]
            cells.append(_cell(axis, found.get(axis.key, found)))
        lines.append(f'| {axis.label} | ' + ' | '.join(cells) + f' | {axis.target or "—"} |')
    if res.get('jitter'):
        lines += ['', 'Next foothold under state noise (the walk without its push):', '',
                  jitter_table(res['jitter'])]
    return '\n'.join(lines)


#: Issue 13's targets per axis, in the axis' own values (drawn in the figure).
TARGETS = {'omega_high': 1.15, 'omega_low': 0.85, 'delay': 0.02, 'delay_compensated': 0.06,
           'lag': 0.05, 'lag_compensated': 0.05, 'noise': 0.005}


def plot_frontier(res: dict[str, Any], path: str) -> None:
    """Draw the frontier into the PNG file ``path``.

    Per axis a bar per method from the ideal robot to its frontier, its value under the
    method's name (``≥``: the whole range passed; a cross: even the ideal walk failed),
    issue 13's target dashed.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    methods = list(res['methods'])
    colours = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red')
    rows = -(-len(AXES) // 3)
    fig, panels = plt.subplots(rows, 3, figsize=(14, 2.9 * rows))
    for panel in panels.ravel()[len(AXES):]:
        panel.set_visible(False)
    for panel, axis in zip(panels.ravel(), AXES):
        start, end = axis.full[0], axis.full[-1]
        scale = 1e3 if axis.kind in ('delay', 'lag', 'noise') else 1.0
        labels = list(methods)
        for row, method in enumerate(methods):
            found = res['methods'][method].get(axis.key, {})
            value = found.get('value')
            if value is None:
                panel.plot([start * scale], [row], 'x', color='k', markersize=9)
                labels[row] += '\nfails ideal'
                continue
            colour = colours[row % len(colours)]
            panel.barh(row, (value - start) * scale, left=start * scale, color=colour,
                       height=0.6)
            panel.plot([value * scale], [row], 'o', color=colour)
            labels[row] += ('\n≥ ' if found.get('beyond') else '\n') + axis.show(value)
        if axis.key in TARGETS:
            panel.axvline(TARGETS[axis.key] * scale, color='k', linestyle='--', linewidth=1)
        unit = {'delay': ' [ms]', 'lag': ' [ms]', 'noise': ' [mm]', 'omega': ' ratio',
                'combined': ' s', 'push': ' dv_x [m/s]'}[axis.kind]
        panel.set_title(axis.label, fontsize=9)
        panel.set_xlim(sorted((start * scale, end * scale)))
        panel.set_xlabel(axis.kind + unit, fontsize=8)
        panel.set_yticks(range(len(methods)))
        panel.set_yticklabels(labels, fontsize=7)
        panel.invert_yaxis()
    fig.suptitle('bipedplan bench --robustness: largest imperfection still ending at rest '
                 'on the goal (x: even the ideal walk failed; dashed: issue 13 target)',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
