# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Test-session set-up: DDS on this machine and on a domain no concurrent run uses.

Before anything imports rclpy the session takes a ROS domain id of its own, inherited by
every process a test starts: ``BIPEDPLAN_TEST_DOMAIN_ID`` when it is set (so a session can
be pointed at a domain, and the pytest runs a test starts share their parent's), else the
first of 1-101 (the ids that are safe, see ros-notes) whose lock file in the temporary
directory this process can lock. The lock is held until the session ends (or its process
dies), so two runs at once never share a domain.
"""

import fcntl
import os
from pathlib import Path
import tempfile

import pytest

DOMAIN_IDS = range(1, 102)
LOCK_DIR = Path(tempfile.gettempdir()) / 'bipedplan-test-domains'
#: Tests that start ROS processes or nodes get this timeout [s] unless they set one
#: (pytest-timeout: the test fails and its fixtures stop the processes they started).
NODE_TEST_TIMEOUT = 300
NODE_MODULES = ('test_bringup', 'test_bringup_no_sim', 'test_closed_loop', 'test_colcon',
                'test_lifecycle', 'test_node', 'test_plot', 'test_recorder', 'test_robustness',
                'test_sim', 'test_sim_time', 'test_surface', 'test_two_robots', 'test_viewers')


def take_domain_id(ids: range = DOMAIN_IDS, lock_dir: Path = LOCK_DIR) -> tuple[int, int]:
    """(domain id, open lock file descriptor) of the first id of ``ids`` not locked.

    Tried from an offset of this process's id, so that concurrent runs rarely contend.

    Raises:
        RuntimeError: every id is locked by another run.
    """
    lock_dir.mkdir(parents=True, exist_ok=True)
    start = os.getpid() % len(ids)
    for k in range(len(ids)):
        domain = ids[(start + k) % len(ids)]
        fd = os.open(lock_dir / f'{domain}.lock', os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        os.ftruncate(fd, 0)
        os.write(fd, f'{os.getpid()}\n'.encode())
        return domain, fd
    raise RuntimeError(f'every ROS domain id {ids.start}-{ids.stop - 1} is locked in '
                       f'{lock_dir}: too many concurrent test runs')


os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
if 'BIPEDPLAN_TEST_DOMAIN_ID' not in os.environ:
    _DOMAIN, _LOCK = take_domain_id()      # (the descriptor stays open: the lock is held)
    os.environ['BIPEDPLAN_TEST_DOMAIN_ID'] = str(_DOMAIN)
os.environ['ROS_DOMAIN_ID'] = os.environ['BIPEDPLAN_TEST_DOMAIN_ID']
os.environ.setdefault('MPLBACKEND', 'Agg')


def pytest_collection_modifyitems(items: list) -> None:
    """Give the tests of the node modules NODE_TEST_TIMEOUT unless they set a timeout."""
    for item in items:
        module = item.module.__name__.rsplit('.', 1)[-1] if item.module else ''
        if module in NODE_MODULES and item.get_closest_marker('timeout') is None:
            item.add_marker(pytest.mark.timeout(NODE_TEST_TIMEOUT))
