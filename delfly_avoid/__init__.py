# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""delfly_avoid: appearance-variation and optic-flow obstacle avoidance for the DelFly II."""
