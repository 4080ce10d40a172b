# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What was measured on what: the machine, its libraries and the bipedplan revision."""

from __future__ import annotations

import os
from pathlib import Path
import platform
import subprocess

import numpy as np

#: The installed package's folder: the revision is that of the checkout it lives in.
PACKAGE = Path(__file__).resolve().parents[2]


def machine() -> str:
    """One line naming the machine and the libraries."""
    import scipy

    blas = ''
    try:
        from threadpoolctl import threadpool_info

        info = [i for i in threadpool_info() if i.get('user_api') == 'blas']
        if info:
            blas = f', BLAS {info[0].get("internal_api")} {info[0].get("architecture")}'
    except ImportError:
        pass
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo', encoding='ascii', errors='replace') as stream:
            for line in stream:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return (f'{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy '
            f'{np.__version__}, scipy {scipy.__version__}{blas}')


def revision() -> str:
    """The git commit measured (``+dirty`` when the package has local changes).

    ``BIPEDPLAN_BENCH_REVISION`` overrides it (a run from an exported tree); outside a git
    checkout (an installed copy) it is ``unknown``.
    """
    if os.environ.get('BIPEDPLAN_BENCH_REVISION'):
        return os.environ['BIPEDPLAN_BENCH_REVISION']
    try:
        head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=PACKAGE,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--', '.'], cwd=PACKAGE,
                               capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return (head or 'unknown') + ('+dirty' if dirty.strip() else '')
