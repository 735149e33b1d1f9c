# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Test-run isolation: every run gets its own ROS_DOMAIN_ID, discovery stays on loopback."""

import os
import random

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# A domain of this run's own, 1-101: DDS ports of higher ids fall into Linux's ephemeral
# port range (32768-60999) and can collide there. DELFLY_TEST_DOMAIN_ID pins one (the
# Makefile draws it and prints it first); the user's ROS_DOMAIN_ID is never reused.
_seed = os.getpid() ^ int.from_bytes(os.urandom(4), 'little')
os.environ['ROS_DOMAIN_ID'] = os.environ.get('DELFLY_TEST_DOMAIN_ID',
                                             str(random.Random(_seed).randint(1, 101)))
os.environ['MAVLINK20'] = '1'   # before any pymavlink import, in this process and children


def pytest_report_header(config):
    """Show the isolation settings at the top of the test output."""
    return (f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]} '
            f'ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]}')
