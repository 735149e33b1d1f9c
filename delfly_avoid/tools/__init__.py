# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Command-line tools: dictionary learning, demos, plots and benchmarks."""
