# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""ament_pep257 over the package, its tests and setup.py, with setup.cfg's [pydocstyle]."""

from __future__ import annotations

import configparser

from ament_pep257.main import generate_pep257_report
from lint_helpers import in_rework, PATHS, REWORK
from node_helpers import REPO
import pytest


@pytest.fixture(scope='module')
def findings() -> list[str]:
    """ament_pep257's findings with setup.cfg [pydocstyle] (convention, add-ignore)."""
    config = configparser.ConfigParser()
    config.read(REPO / 'setup.cfg')
    options = config['pydocstyle']
    report = generate_pep257_report([str(path) for path in PATHS], [], '', '',
                                    options['convention'], options.get('add-ignore', ''), '')
    return [f'{name}:{e["linenumber"]}: {e["category"]} {e["message"]}'
            for name, errors in report for e in errors]


def test_pep257(findings) -> None:
    """The docstrings pass ament_pep257 with the Google convention of setup.cfg."""
    errors = [e for e in findings if not in_rework(e.split(':', 1)[0])]
    assert not errors, f'{len(errors)} docstring errors:\n' + '\n'.join(errors)


@pytest.mark.skipif(not REWORK, reason='no test file in rework (lint_helpers.REWORK)')
@pytest.mark.xfail(strict=True, reason='test files in rework (lint_helpers.REWORK)')
def test_pep257_of_the_files_in_rework(findings) -> None:
    """The files in rework pass too (once they do, they come off REWORK)."""
    errors = [e for e in findings if in_rework(e.split(':', 1)[0])]
    assert not errors, '\n'.join(errors)
