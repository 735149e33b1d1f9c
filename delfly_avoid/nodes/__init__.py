# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Thin rclpy adapters, one module per executable.

Shared plumbing: ``common`` (running a node), ``parameters``, ``diagnostics`` and
``messages`` (QoS, stamps, cue messages, camera input).
"""
