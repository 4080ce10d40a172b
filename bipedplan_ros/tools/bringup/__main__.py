# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``python -m bipedplan_ros.tools.bringup``: the same as the ``bringup`` console script."""

import sys

from . import main

sys.exit(main())
