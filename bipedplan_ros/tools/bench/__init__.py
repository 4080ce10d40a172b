# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The benchmark behind ``bipedplan bench``: bipedplan beside its baselines (preview
control, LIPM MPC, placo) on the same walks, in the same run.
"""
