# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Measure 5: peak RSS (VmHWM) of ``planner_node`` fed states for some minutes.

The node runs as its own process with the package's ``config/planner.yaml``; the load
comes from :mod:`.state_publisher` in another process, so that the figure is the node's
alone. The kernel's ``/proc/PID/status`` gives VmRSS and VmHWM.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Any

PUBLISHER = 'bipedplan_ros.tools.bench.state_publisher'


def status_kb(pid: int) -> dict[str, int]:
    """VmHWM and VmRSS [kB] of the process ``pid``."""
    out = {}
    with open(f'/proc/{pid}/status', encoding='ascii') as stream:
        for line in stream:
            key, _, value = line.partition(':')
            if key in ('VmHWM', 'VmRSS'):
                out[key] = int(value.split()[0])
    return out


def _environment() -> dict[str, str]:
    """This process's environment, on localhost and a domain of its own unless one is set."""
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(1 + (os.getpid() + 7) % 101))
    return env


def _stop(node: subprocess.Popen) -> None:
    """SIGINT the node, SIGKILL after 10 s."""
    if node.poll() is None:
        node.send_signal(2)
        try:
            node.wait(10)
        except subprocess.TimeoutExpired:
            node.kill()


def _feed(node: subprocess.Popen, rate: float, seconds: float, namespace: str, logs: Path,
          env: dict[str, str]) -> tuple[list[tuple[float, dict[str, int]]], str, dict]:
    """Run the publisher against ``node``: RSS samples on the way, states sent, RSS at end."""
    pub = subprocess.Popen([sys.executable, '-m', PUBLISHER, f'{rate:g}', f'{seconds:g}',
                            namespace], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                           stderr=open(logs / 'publisher.log', 'wb'), env=env, text=True)
    samples = []
    begin = time.monotonic()
    while pub.poll() is None:
        time.sleep(min(5.0, max(seconds / 20.0, 0.5)))
        if node.poll() is not None:
            break
        samples.append((time.monotonic() - begin, status_kb(node.pid)))
    sent = pub.communicate(timeout=30)[0].strip()
    end_kb = status_kb(node.pid) if node.poll() is None else {}
    return samples, sent, end_kb


def measure_memory(minutes: float, rate: float = 500.0) -> dict[str, Any]:
    """Peak RSS of ``planner_node`` fed ``rate`` Hz states for ``minutes``."""
    from ..bringup import package_config

    exe = Path(sys.executable).with_name('planner_node')
    if not exe.exists():
        return {'error': f'{exe} not found: not measured'}
    seconds = 60.0 * minutes
    env = _environment()
    ns = f'/bench_mem_{os.getpid()}'
    logs = Path(tempfile.mkdtemp(prefix='bipedplan_bench_mem_'))
    node = subprocess.Popen([str(exe), '--ros-args', '--params-file',
                             str(package_config('planner.yaml')), '-r', f'__ns:={ns}'],
                            stdin=subprocess.DEVNULL, stdout=open(logs / 'node.log', 'wb'),
                            stderr=subprocess.STDOUT, env=env)
    try:
        time.sleep(3.0)
        if node.poll() is not None:
            return {'error': f'planner_node exited ({node.returncode}); log in {logs}'}
        start_kb = status_kb(node.pid)
        samples, sent, end_kb = _feed(node, rate, seconds, ns, logs, env)
    finally:
        _stop(node)
    if not end_kb:
        return {'error': f'planner_node died during the run; log in {logs}'}
    half = [s for t, s in samples if t >= seconds / 2.0]
    return {'minutes': minutes, 'rate_hz': rate, 'states_sent': int(sent or 0),
            'start_rss_kb': start_kb.get('VmRSS'), 'peak_rss_kb': end_kb.get('VmHWM'),
            'end_rss_kb': end_kb.get('VmRSS'),
            'rss_half_kb': half[0].get('VmRSS') if half else None,
            'settings': f'planner_node (config/planner.yaml), {rate:g} Hz states, goal 50 m'}
