# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The entry points no other test ran, each through its public entry (issue 18, item 5).

``bringup --bag --plot --push --goal`` (what ``make demo`` runs) and ``--no-push``; the
recorder's ``--flush-interval`` and ``--duration``; ``bipedplan plot BAG`` and ``bipedplan
bench --quick --json`` as console scripts; the README's Python examples, as written.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import re
import subprocess
import sys
import time

from node_helpers import REPO, run_or_kill
import numpy as np
import pytest
from recording_helpers import PUBLISHER, RECORDER

from bipedplan_ros.ros.bag import read_metadata

BIN = Path(sys.executable).parent


def message_counts(bag: str) -> dict[str, int]:
    """``{topic: message_count}`` from the bag's metadata.yaml."""
    return {t['topic_metadata']['name']: t['message_count']
            for t in read_metadata(bag)['topics_with_message_count']}


def bringup(tmp_path: Path, *args: str, timeout: float = 120.0) -> tuple[dict, str]:
    """Run bringup with ``args`` and a summary JSON; return the summary and its output."""
    summary = tmp_path / 'summary.json'
    run = run_or_kill([str(BIN / 'bringup'), '--quiet', '--summary-json', str(summary),
                       '--log-dir', str(tmp_path / 'logs'), *args], timeout=timeout)
    assert run.returncode == 0, run.stdout + run.stderr
    return json.loads(summary.read_text()), run.stdout


def test_bringup_records_plots_and_takes_the_goal_and_push_given(tmp_path) -> None:
    """bringup --bag --plot --push --goal records the run, plots it and walks to that goal.

    The summary has the push given (at its time, recovered) and ends within 10 cm of the goal
    given; the bag holds the planner's references, the robot's state and one push; the PNG
    is written; ``bipedplan plot BAG`` (the console script) draws the same bag.
    """
    bag, png = tmp_path / 'bag', tmp_path / 'run.png'
    summary, out = bringup(tmp_path, '--bag', str(bag), '--plot', str(png),
                           '--push=-0.1,0.15@2.5', '--goal', '1.0,0.3', '--duration', '11')
    assert summary['goal'] == [1.0, 0.3]
    (push,) = summary['pushes']
    assert push['push'] == [-0.1, 0.15] and push['time'] == pytest.approx(2.5, abs=0.3), push
    assert summary['pushes_recovered'] == 1
    assert summary['final_com_error_m'] < 0.1
    assert f'plot {png}' in out and f'bag {bag}' in out
    counts = message_counts(str(bag))
    for topic in ('/com_state', '/zmp_reference', '/com_reference', '/footsteps'):
        assert counts.get(topic, 0) > 50, (topic, counts)
    assert counts.get('/push') == 1, counts
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 20_000
    again = tmp_path / 'again.png'
    plot = run_or_kill([str(BIN / 'bipedplan'), 'plot', str(bag), '--out', str(again)], 120)
    assert plot.returncode == 0, plot.stderr
    assert again.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and again.stat().st_size > 20_000


def test_bringup_no_push_sends_no_push(tmp_path) -> None:
    """bringup --no-push runs the walk without the default push: none sent, none recorded."""
    bag = tmp_path / 'bag'
    summary, _ = bringup(tmp_path, '--no-push', '--goal', '0.6,0.0', '--duration', '7',
                         '--bag', str(bag))
    assert summary['pushes'] == [] and summary['pushes_planned'] == 0, summary
    assert summary['final_com_error_m'] < 0.1
    counts = message_counts(str(bag))
    assert counts.get('/com_state', 0) > 50 and counts.get('/push', 0) == 0, counts


def test_recorder_flushes_every_interval_and_stops_after_its_duration(tmp_path) -> None:
    """recorder --flush-interval 0.2 --duration 4 rewrites its bag while recording.

    The bag's message counts grow while it runs (flushed every 0.2 s, not only at the
    end), and it stops by itself after 4 s with exit status 0, the bag complete.
    """
    log = tmp_path / 'published.jsonl'
    publisher = subprocess.Popen(
        [sys.executable, PUBLISHER, '--log', str(log), '--rounds', '200', '--rate', '20',
         '--linger', '30'], stdout=subprocess.PIPE, text=True)
    bag = tmp_path / 'bag'
    recorder = None
    try:
        assert publisher.stdout.readline().strip() == 'READY'
        started = time.monotonic()
        recorder = subprocess.Popen([RECORDER, '-o', str(bag), '--flush-interval', '0.2',
                                     '--duration', '4'], stderr=subprocess.PIPE, text=True)
        seen = []
        while recorder.poll() is None and time.monotonic() < started + 60:
            if (bag / 'metadata.yaml').exists():
                total = sum(message_counts(str(bag)).values())
                if not seen or total != seen[-1]:
                    seen.append(total)
            time.sleep(0.05)             # (polls the file the recorder rewrites)
        _, err = recorder.communicate(timeout=30)
        elapsed = time.monotonic() - started
    finally:
        if recorder is not None and recorder.poll() is None:
            recorder.kill()
            recorder.wait()
        publisher.kill()
        publisher.wait()
    assert recorder.returncode == 0, err
    assert 3.5 < elapsed < 30.0
    assert len([n for n in seen if n > 0]) >= 5, seen      # rewritten while recording
    assert seen == sorted(seen)
    assert read_metadata(str(bag))['message_count'] == sum(message_counts(str(bag)).values())


def readme_examples() -> list[str]:
    """The ```python blocks of README.md."""
    return re.findall(r'```python\n(.*?)```', (REPO / 'README.md').read_text(), re.S)


def test_the_readme_python_examples_run_as_written(tmp_path) -> None:
    """Every Python example of the README runs in a fresh interpreter, and says what it shows.

    The planner example's references are (N, 2) arrays and the soles (N, 3) poses with (N,)
    support flags, the push is planned from; the core example gives (12)'s length.
    """
    examples = readme_examples()
    assert len(examples) >= 2
    checks = {
        0: ('\nassert ref["zmp"].shape == ref["com"].shape == (len(t), 2)'
            '\nassert ref["left_foot"].shape == (len(t), 3)'
            '\nassert ref["left_support"].shape == (len(t),)'
            '\nassert xy.shape == (len(yaw), 2) == (len(touchdown), 2)'
            '\nassert plan.t0 == 1.3 and isinstance(plan.message, str)\n'),
        1: '\nimport math\nassert abs(variable_step_length(step_basis(0.4), w, 0.05, 0.1)'
           ' - math.exp(0.4 * w) * (0.05 + 0.1 / w)) < 1e-9\n',
    }
    for k, code in enumerate(examples):
        script = tmp_path / f'example_{k}.py'
        script.write_text(code + checks.get(k, ''))
        run = run_or_kill([sys.executable, str(script)], timeout=300, cwd=tmp_path)
        assert run.returncode == 0, f'README example {k}:\n{code}\n{run.stderr}'


@pytest.mark.timeout(900)
def test_bench_quick_writes_its_figures_as_json(tmp_path) -> None:
    """bipedplan bench --quick --json OUT (memory and node rows off) prints its table.

    And the JSON holds the measures it ran: timing, pushes, robustness, tail, quick true.
    """
    out = tmp_path / 'bench.json'
    run = run_or_kill([str(BIN / 'bipedplan'), 'bench', '--quick', '--json', str(out),
                       '--memory-minutes', '0'], timeout=840,
                      env=dict(os.environ, MPLBACKEND='Agg'))
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    data = json.loads(out.read_text())
    assert data['quick'] is True
    for key in ('timing', 'push', 'robustness', 'tail', 'profile'):
        assert key in data, key
    assert 'skipped in --quick' in data['node']['error']
    assert 'bipedplan bench --quick' in run.stdout
    assert np.isfinite(json.dumps(data).count('"')) and 'NaN' not in out.read_text()
