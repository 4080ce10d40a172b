# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The test session's set-up (conftest.py): domain ids no two concurrent runs share."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import take_domain_id

HERE = os.path.dirname(os.path.abspath(__file__))
#: A second process taking an id from the same lock directory, printing it.
OTHER = ('import sys; sys.path.insert(0, {here!r}); from pathlib import Path; '
         'from conftest import take_domain_id; '
         'print(take_domain_id(range(1, {n}), Path({locks!r}))[0])')


def other_process_takes(lock_dir, n: int) -> subprocess.CompletedProcess:
    """Run take_domain_id(range(1, n), lock_dir) in another process."""
    code = OTHER.format(here=HERE, n=n, locks=str(lock_dir))
    return subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ, BIPEDPLAN_TEST_DOMAIN_ID='1'))


def test_concurrent_runs_take_different_domain_ids(tmp_path) -> None:
    """While one process holds an id, another gets a different one; with none left it fails.

    Once the first releases its lock (closes it, or exits), the id can be taken again.
    """
    domain, fd = take_domain_id(range(1, 3), tmp_path)
    try:
        other = other_process_takes(tmp_path, 3)
        assert other.returncode == 0, other.stderr
        assert int(other.stdout) in (1, 2) and int(other.stdout) != domain
        second, fd2 = take_domain_id(range(1, 3), tmp_path)
        try:
            full = other_process_takes(tmp_path, 3)
            assert full.returncode != 0 and 'every ROS domain id 1-2 is locked' in full.stderr
        finally:
            os.close(fd2)
    finally:
        os.close(fd)
    again = other_process_takes(tmp_path, 3)
    assert again.returncode == 0 and int(again.stdout) in (1, 2), again.stderr


def test_this_session_holds_the_lock_of_its_domain_id() -> None:
    """The session's ROS_DOMAIN_ID is in 0-101 and, unless given, locked by this process."""
    domain = int(os.environ['ROS_DOMAIN_ID'])
    assert 0 <= domain <= 101
    assert os.environ['ROS_DOMAIN_ID'] == os.environ['BIPEDPLAN_TEST_DOMAIN_ID']
    import conftest

    if hasattr(conftest, '_LOCK'):
        assert conftest._DOMAIN == domain
        lock = conftest.LOCK_DIR / f'{domain}.lock'
        assert lock.read_text().strip() == str(os.getpid())
