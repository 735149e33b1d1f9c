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

Every module and both launch files: each part imports only the parts that
``delfly_avoid.LAYERS`` lets it (docs/design.md shows the same table); no ground-station
node or launch file reaches the simulator, nor the optic_flow node the controller, in the
graph and at run time (sys.modules); no module imports itself round a circle. The walker is
checked on a graph with a known circle first.
"""

import ast
import os
import subprocess
import sys

from delfly_avoid import LAYERS
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GROUND_STATION = ('camera_source', 'texton_entropy', 'optic_flow', 'rudder_controller',
                  'mavlink_bridge', 'bag_recorder')


def module_files():
    """Return {module name: path} of every module of the package, and of launch/'s files."""
    out = {}
    for folder, _dirs, files in os.walk(os.path.join(ROOT, 'delfly_avoid')):
        for f in files:
            if f.endswith('.py'):
                path = os.path.join(folder, f)
                name = os.path.relpath(path, ROOT)[:-3].replace(os.sep, '.')
                out[name[:-len('.__init__')] if name.endswith('.__init__') else name] = path
    for f in sorted(os.listdir(os.path.join(ROOT, 'launch'))):
        if f.endswith('.launch.py'):       # launch.ground_station, launch.sim
            out['launch.' + f[:-len('.launch.py')]] = os.path.join(ROOT, 'launch', f)
    return out


def part(module):
    """Return the part of the package a module belongs to (LAYERS' key), or 'launch'."""
    bits = module.split('.')
    return 'launch' if bits[0] == 'launch' else (bits[1] if len(bits) > 1 else '')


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


def test_the_walker_sees_the_launch_files():
    g = graph()
    assert 'delfly_avoid.system' in g['launch.ground_station']
    assert 'delfly_avoid.sim.system' in g['launch.sim']


# the one module of each part that may reach a part LAYERS does not give it
EXCEPTIONS = {'delfly_avoid.nodes.delfly_sim': {'sim'}, 'delfly_avoid.nodes.markers': {'sim'},
              'launch.sim': {'sim'}}


def test_each_part_imports_only_what_its_layer_allows():
    g = graph()
    assert set(LAYERS) >= {part(m) for m in g} - {'', 'launch'}
    bad = []
    for module, targets in g.items():
        me = part(module)
        allowed = {me, ''} | set(LAYERS.get(me, ('', ()))[1]) | EXCEPTIONS.get(module, set())
        if me == 'launch':
            allowed |= {'system'}
        bad += [(module, t) for t in sorted(targets) if part(t) not in allowed]
    assert not bad, bad


def test_the_layers_have_no_circle_and_the_tools_are_on_top():
    below = {p: set(deps) for p, (_, deps) in LAYERS.items()}
    # cues and vision share one layer (cues reads vision.lens, vision's cores the cue table)
    merged = {p: {('vision' if d == 'cues' else d) for d in deps} - {p}
              for p, deps in below.items() if p != 'cues'}
    merged['vision'] -= {'vision'}
    assert circles({p: {d for d in ds if d in merged} for p, ds in merged.items()}) == []
    assert below['tools'] == set(LAYERS) - {'tools'}
    assert not below['base']


def test_the_design_doc_shows_the_layers():
    text = open(os.path.join(ROOT, 'docs', 'design.md'), encoding='utf-8').read()
    for p, (what, deps) in LAYERS.items():
        row = f'| `{p}` | {what} | {", ".join(f"`{d}`" for d in deps) or "nothing"} |'
        assert row in text, row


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


def _loaded(code):
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().splitlines()[-1]


# a launch file run with stand-ins for launch and launch_ros (not installable here)
LAUNCH_STUBS = (
    'import sys, types\n'
    'for mod, names in {"launch": ["LaunchDescription"], "launch.actions": '
    '["DeclareLaunchArgument", "TimerAction", "Shutdown"], "launch.conditions": '
    '["UnlessCondition"], "launch.substitutions": ["LaunchConfiguration", '
    '"PathJoinSubstitution", "EqualsSubstitution"], "launch_ros": [], '
    '"launch_ros.actions": ["Node"]}.items():\n'
    '    m = types.ModuleType(mod)\n'
    '    for n in names:\n'
    '        setattr(m, n, type(n, (), {"__init__": lambda self, *a, **k: None}))\n'
    '    sys.modules[mod] = m\n'
    'import ament_index_python.packages as a\n'
    'a.get_package_share_directory = lambda p: "/nonexistent"\n')


def test_the_ground_station_launch_loads_no_module_of_the_simulator():
    code = (LAUNCH_STUBS + 'import runpy\n'
            'ns = runpy.run_path("launch/ground_station.launch.py")\n'
            'ns["generate_launch_description"]()\n'
            'assert "delfly_avoid.system" in sys.modules\n'
            "print(sorted(m for m in sys.modules if m.startswith('delfly_avoid.sim')))")
    assert _loaded(code) == '[]'


def test_the_optic_flow_node_loads_no_module_of_the_controller():
    code = ('import sys, delfly_avoid.nodes.optic_flow\n'
            'from delfly_avoid.base import params\n'
            'params.rows_of("optic_flow")\n'
            "print(sorted(m for m in sys.modules if m.startswith('delfly_avoid.control')))")
    assert _loaded(code) == '[]'


def test_delfly_sim_is_the_node_that_does():
    assert 'delfly_avoid.sim.world' in reachable(graph(), 'delfly_avoid.nodes.delfly_sim')
