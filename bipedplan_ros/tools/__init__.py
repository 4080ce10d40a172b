# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What users run around the planner.

The command line, scenario files, figures and bag plots, the bring-up script, and the benchmark
(:mod:`.bench`).
"""
