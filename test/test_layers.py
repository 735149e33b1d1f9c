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

"""
The package's import graph (every import, at module level or inside a function).

No ground-station node reaches the simulator or the tools; no module imports itself
round a circle. The walker is checked on a graph with a known circle first.
"""

import ast
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GROUND_STATION = ('camera_source', 'texton_entropy', 'optic_flow', 'rudder_controller',
                  'mavlink_bridge', 'bag_recorder')


def module_files():
    """Return {module name: path} of every module of the package."""
    out = {}
    for folder, _dirs, files in os.walk(os.path.join(ROOT, 'delfly_avoid')):
        for f in files:
            if f.endswith('.py'):
                path = os.path.join(folder, f)
                name = os.path.relpath(path, ROOT)[:-3].replace(os.sep, '.')
                out[name[:-len('.__init__')] if name.endswith('.__init__') else name] = path
    return out


def imported_by(path, name, modules):
    """Return the modules of the package that one module names (anywhere in it)."""
    package = name if path.endswith('__init__.py') else name.rsplit('.', 1)[0]
    found = set()
    for node in ast.walk(ast.parse(open(path, encoding='utf-8').read())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split('.')
                base = '.'.join(parts[:len(parts) - node.level + 1] +
                                ([node.module] if node.module else []))
            else:
                base = node.module
            subs = [f'{base}.{a.name}' for a in node.names]
            # ``from . import x`` imports the module x; ``from .m import f`` imports m
            targets = [s for s in subs if s in modules]
            if len(targets) < len(subs):
                targets.append(base)
        else:
            continue
        found.update(t for t in targets if t in modules and t != name)
    return found


def graph():
    modules = module_files()
    return {name: imported_by(path, name, modules) for name, path in modules.items()}


def reachable(g, start):
    seen, todo = set(), [start]
    while todo:
        for nxt in g[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def circles(g):
    """Return the strongly connected sets of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = set()
            while True:
                w = stack.pop()
                on.discard(w)
                part.add(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10000))
    for v in g:
        if v not in index:
            visit(v)
    return out


def test_the_walker_finds_a_known_circle_and_reach():
    g = {'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}, 'e': set()}
    assert circles(g) == [['a', 'b', 'c']]
    assert reachable(g, 'd') == {'a', 'b', 'c'}
    assert circles({'a': {'b'}, 'b': set()}) == []


def test_the_graph_sees_relative_function_level_imports():
    g = graph()
    # lockstep imports the control package; doc_tables topics; batch the generator
    assert 'delfly_avoid.control' in g['delfly_avoid.sim.lockstep']
    assert 'delfly_avoid.topics' in g['delfly_avoid.tools.doc_tables']
    assert 'delfly_avoid.sim.generator' in g['delfly_avoid.tools.batch']
    # a function-level import counts (nodes.common imports params inside help_text)
    assert 'delfly_avoid.base.params' in g['delfly_avoid.nodes.common']


def test_no_import_circle_in_the_package():
    assert circles(graph()) == []


@pytest.mark.parametrize('node', GROUND_STATION)
def test_no_ground_station_node_imports_the_simulator_or_the_tools(node):
    g = graph()
    reached = reachable(g, f'delfly_avoid.nodes.{node}')
    bad = sorted(m for m in reached if m.startswith(('delfly_avoid.sim', 'delfly_avoid.tools')))
    assert not bad, bad
    # and at run time: what importing the node's module loads
    code = (f'import sys, delfly_avoid.nodes.{node}; '
            "print(sorted(m for m in sys.modules if m.startswith('delfly_avoid.sim')))")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == '[]'


def test_delfly_sim_is_the_node_that_does():
    assert 'delfly_avoid.sim.world' in reachable(graph(), 'delfly_avoid.nodes.delfly_sim')
