# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""ament_flake8 over the package, its tests and setup.py, with the settings of setup.cfg."""

from __future__ import annotations

from ament_flake8.main import main_with_errors
from lint_helpers import in_rework, PATHS, REWORK
from node_helpers import REPO
import pytest


@pytest.fixture(scope='module')
def findings() -> list[str]:
    """What ament_flake8 finds with setup.cfg [flake8], one run for both tests."""
    _, errors = main_with_errors(argv=['--config', str(REPO / 'setup.cfg'),
                                       *(str(path) for path in PATHS)])
    return errors


def test_flake8(findings) -> None:
    """The package passes ament_flake8 with the settings of setup.cfg.

    setup.cfg [flake8]: ament's settings, Google docstrings, bipedplan_ros the application's
    imports; the files in rework aside.
    """
    errors = [e for e in findings if not in_rework(e.split(':', 1)[0])]
    assert not errors, f'{len(errors)} code style errors or warnings:\n' + '\n'.join(errors)


@pytest.mark.skipif(not REWORK, reason='no test file in rework (lint_helpers.REWORK)')
@pytest.mark.xfail(strict=True, reason='test files in rework (lint_helpers.REWORK)')
def test_flake8_of_the_files_in_rework(findings) -> None:
    """The files in rework pass too (once they do, they come off REWORK)."""
    errors = [e for e in findings if in_rework(e.split(':', 1)[0])]
    assert not errors, '\n'.join(errors)
