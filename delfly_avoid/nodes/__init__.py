# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Thin rclpy adapters, one module per executable, plus shared plumbing in common."""
