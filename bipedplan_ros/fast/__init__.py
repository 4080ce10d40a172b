# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Compiled kernels (numba) of the replan and of the closed-form evaluation, each beside the
plain numpy formula it implements.
"""
