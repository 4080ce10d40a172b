# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Run ``test/bag_publisher.py`` and the ``recorder`` console script as two processes."""

from __future__ import annotations

import base64
import json
import os
import re
import select
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PUBLISHER = os.path.join(HERE, 'bag_publisher.py')
RECORDER = os.path.join(os.path.dirname(sys.executable), 'recorder')


def _wait_line(process, wanted, timeout) -> None:
    """Read ``process``'s stdout until a line equal to ``wanted``; fail after ``timeout``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([process.stdout], [], [], 0.1)
        if ready:
            line = process.stdout.readline()
            if not line:
                raise RuntimeError(f'publisher exited before {wanted!r}')
            if line.strip() == wanted:
                return
    raise TimeoutError(f'no {wanted!r} from the publisher within {timeout} s')


def _wait_recorded(stderr_path: str, log: str, topics: tuple, timeout: float) -> None:
    """Until the recorder's progress lines count every message the publisher logged.

    Of ``topics`` only, when given (names as the publisher logs them).
    """
    wanted = {t.lstrip('/') for t in topics}
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with open(log, encoding='utf-8') as stream:
            published = sum(1 for line in stream
                            if not wanted or json.loads(line)['topic'].lstrip('/') in wanted)
        with open(stderr_path, encoding='utf-8') as stream:
            counts = re.findall(r'\[recorder\] +[0-9.]+ s +([0-9]+) msgs', stream.read())
        if counts and int(counts[-1]) >= published:
            return
        time.sleep(0.1)                  # (the recorder reports once per progress interval)
    raise TimeoutError(f'the recorder did not count all {published} messages in {timeout} s')


def record_session(workdir, stop='SIGINT', rounds=40, rate=20.0, kill_after=None,
                   topics=(), ros_args=()) -> dict:
    """Publish known messages in one process and record them with ``recorder`` in another.

    :param stop: signal that ends the recorder: ``SIGINT`` or ``SIGTERM`` once the
        publisher is done and the recorder has counted every message it published, or
        ``SIGKILL`` ``kill_after`` seconds into the stream.
    :returns: dict with ``bag`` (directory), ``log`` (the publisher's JSON-lines log),
        ``stop_time`` (wall clock [s] when the signal was sent), ``returncode`` and
        ``stderr`` of the recorder.
    """
    os.makedirs(workdir, exist_ok=True)
    bag = os.path.join(workdir, 'bag')
    log = os.path.join(workdir, 'published.jsonl')
    extra = ['--ros-args', *ros_args] if ros_args else []
    publisher = subprocess.Popen(
        [sys.executable, PUBLISHER, '--log', log, '--rounds', str(rounds), '--rate',
         str(rate), '--linger', '60', '--wait-topics', ','.join(topics), *extra],
        stdout=subprocess.PIPE, text=True)
    recorder = None
    stderr_path = os.path.join(workdir, 'recorder.stderr')
    try:
        _wait_line(publisher, 'READY', 20)
        with open(stderr_path, 'w', encoding='utf-8') as stderr:
            recorder = subprocess.Popen(
                [RECORDER, '-o', bag, '--progress-interval', '1', *topics, *extra],
                stderr=stderr)
        _wait_line(publisher, 'STREAMING', 30)
        if stop == 'SIGKILL':
            time.sleep(kill_after)
        else:
            _wait_line(publisher, 'DONE', rounds / rate + 20)
            _wait_recorded(stderr_path, log, topics, 20.0)
        stop_time = time.time()
        recorder.send_signal(getattr(signal, stop))
        returncode = recorder.wait(timeout=20)
    finally:
        if recorder is not None and recorder.poll() is None:
            recorder.kill()
            recorder.wait()
        publisher.send_signal(signal.SIGINT)
        try:
            publisher.wait(timeout=10)
        except subprocess.TimeoutExpired:
            publisher.kill()
            publisher.wait()
    with open(stderr_path, encoding='utf-8') as stream:
        stderr_text = stream.read()
    return {'bag': bag, 'log': log, 'stop_time': stop_time, 'returncode': returncode,
            'stderr': stderr_text}


def published_messages(log) -> dict[str, tuple[str, list[bytes]]]:
    """Return ``{absolute topic: (type, [CDR bytes, ...])}`` from the publisher's log."""
    messages = {}
    with open(log, encoding='utf-8') as stream:
        for line in stream:
            entry = json.loads(line)
            topic = '/' + entry['topic'].lstrip('/')
            messages.setdefault(topic, (entry['type'], []))[1].append(
                base64.b64decode(entry['cdr']))
    return messages
