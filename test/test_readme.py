# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""The README's topic and parameter tables are the code's (tools/doc_tables.py)."""

import os

from delfly_avoid import params as P
from delfly_avoid.tools.doc_tables import tables
import pytest

README = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                      'README.md')


@pytest.mark.parametrize('node', sorted(P.NODES))
def test_readme_has_the_nodes_tables(node):
    text = open(README, encoding='utf-8').read()
    assert tables(node) in text, f'README tables of {node} are stale: ' \
        'paste `python -m delfly_avoid.tools.doc_tables`'


def test_readme_names_the_two_commands_and_ci_runs_the_test_command():
    text = open(README, encoding='utf-8').read()
    assert 'make demo' in text and 'make test' in text
    ci = open(os.path.join(os.path.dirname(README), '.ci', 'run'), encoding='utf-8').read()
    assert 'make test' in ci
