# Copyright 2026 delfly_avoid developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Test-run isolation: every run gets its own ROS_DOMAIN_ID, discovery stays on loopback."""

import os
import random

import pytest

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


@pytest.fixture(autouse=True)
def _sweep_shared_memory_of_killed_processes():
    """After each test: the files of the processes it killed, once nothing maps them."""
    yield
    from harness import sweep_killed
    sweep_killed()


@pytest.fixture
def tester(request):
    """A RosTester of the test's module: subscriptions, publishers, parameter calls."""
    from harness import RosTester
    with RosTester(f'tester_{request.module.__name__}') as t:
        yield t


def pytest_collection_modifyitems(session, config, items):
    """Start the live node of test_zz_shared_memory.py before the first test runs."""
    if any(item.module.__name__ == 'test_zz_shared_memory' for item in items):
        from harness import Sentinel
        config.delfly_sentinel = Sentinel()


def pytest_unconfigure(config):
    """Stop it after the last test."""
    sentinel = getattr(config, 'delfly_sentinel', None)
    if sentinel is not None:
        sentinel.stop()
