# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What the ament linter tests check, and the files whose findings wait for their rework."""

from __future__ import annotations

from node_helpers import REPO

#: What the linters check: the package, its tests and setup.py.
PATHS = (REPO / 'bipedplan_ros', REPO / 'test', REPO / 'setup.py')
#: Test files being reworked (issue 18) while the lint findings were fixed everywhere else:
#: their findings are expected until that rework lands (a strict xfail says when they are
#: gone, and then the file comes off this list).
REWORK: tuple[str, ...] = ()


def in_rework(path: str) -> bool:
    """Whether a finding's file is one of REWORK."""
    relative = str(path).replace(str(REPO) + '/', '')
    return relative in REWORK
