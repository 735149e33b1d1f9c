# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Software-in-the-loop DelFly simulator: world, renderer, vehicle, MAVLink vehicle end."""
