# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Measurements that run as a process of their own, and how the benchmark reads them back.

The node benchmarks (:mod:`.node_latency`, :mod:`.node_loop`) start nodes and DDS
participants of their own: the bench runs each as ``python -m MODULE ... --json FILE`` and
reads the figures it wrote (its printed table is for people).
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
import tempfile
from typing import Any

from .settings import log


def write_figures(path: str | None, figures: dict[str, Any]) -> None:
    """Write a measurement's ``figures`` as JSON to ``path`` (nothing when None)."""
    if path:
        Path(path).write_text(json.dumps(figures, indent=1))


def run_measurement(module: str, arguments: list[str], timeout: float,
                    what: str) -> dict[str, Any]:
    """Run ``module`` with ``arguments`` as a process; its figures with ``arguments``.

    Or ``{'error': ...}`` saying why there are none (timed out, or the process wrote nothing:
    then the tail of its stderr).
    """
    with tempfile.TemporaryDirectory(prefix='bipedplan_measure_') as tmp:
        out = Path(tmp) / 'figures.json'
        cmd = [sys.executable, '-m', module, *arguments, '--json', str(out)]
        log(f'{what}: ' + ' '.join(cmd[1:]))
        base = {'command': ' '.join(cmd[1:]), 'arguments': ' '.join(arguments)}
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {**base, 'error': f'{what} timed out: not measured'}
        if not out.exists():
            return {**base, 'returncode': proc.returncode,
                    'error': f'{what} wrote no figures: not measured; stderr tail: '
                             + proc.stderr[-300:]}
        return {**base, 'returncode': proc.returncode, **json.loads(out.read_text())}
