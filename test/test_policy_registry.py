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
Policies are plug-ins: a new one is one module and one registry line; behaviour unchanged.

* A minimal policy, defined here in one place, becomes a ``controller`` choice with its
  parameters on the node (and so in the params file and docs/nodes.md), and flies through
  :class:`RudderController` and the in-process engine.
* The recorded lock-step flights (every shipped room, both policies: test/data/
  lockstep_flights.json, flown before the policies became plug-ins) come out the same.
* The layers: nothing under the cores, ``sim/`` or ``evaluation`` imports the node layer
  (``params``, ``nodes``), and every node default a core owns is that core's.
"""

import ast
from dataclasses import dataclass, fields
import json
import os

from cue_streams import deliveries, digest, replay
from delfly_avoid.base import params as P
from delfly_avoid.base.configs import field_default
from delfly_avoid.base.spec import Param
from delfly_avoid.control import (ControlConfig, Decision, Event, Plugin, register,
                                  RudderController, STRAIGHT, TURNING, unregister)
from flight_records import batch_table, FLIGHTS, PATH, record
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# ----------------------------------------------------------------- a minimal policy, whole
@dataclass
class BangConfig:
    """Turn left at full rudder for ``turn_s`` whenever tau_OF is below ``tau_max``."""

    tau_max: float = 1.0
    turn_s: float = 0.5


class BangPolicy:
    """The smallest policy: one threshold, one fixed turn."""

    needs = frozenset()

    def __init__(self, config):
        self.config, self.state, self.turns, self.gate_blocks = config, STRAIGHT, 0, 0
        self.until = None

    def counters(self):
        return {'turns': self.turns, 'gate_blocks': self.gate_blocks}

    def abort(self):
        ended, self.state, self.until = self.state == TURNING, STRAIGHT, None
        return ended

    def decide(self, t, image):
        own = self.config.policies['bang']
        if self.state == TURNING and t < self.until:
            return Decision(1.0, TURNING)
        self.abort()
        if image is None or not 0 <= image.tau < own.tau_max:
            return Decision(0.0, STRAIGHT)
        self.state, self.until, self.turns = TURNING, t + own.turn_s, self.turns + 1
        return Decision(1.0, TURNING, Event(t, ['optic_flow'], image.reported, image.stamp,
                                            'left'), ['optic_flow'])


BANG = Plugin('bang', BangPolicy, BangConfig, summary='a test policy', params=(
    Param('tau_max', 1.0, 'Turn when tau_OF is below this.', lo=0.0, hi=10.0, unit='s'),
    Param('turn_s', 0.5, 'Turn this long.', lo=0.0, hi=10.0, unit='s')))


@pytest.fixture
def bang():
    register(BANG)
    try:
        yield BANG
    finally:
        unregister('bang')


def test_a_policy_is_one_module_and_one_registry_line(bang):
    from delfly_avoid.tools.doc_tables import tables
    spec = P.spec('rudder_controller', 'bang.tau_max')
    assert (spec.default, spec.unit) == (1.0, 's')
    assert 'bang' in P.spec('rudder_controller', 'controller').choices
    assert P.defaults('rudder_controller')['bang.turn_s'] == 0.5
    assert '| `bang.tau_max` | `1.0` | 0 .. 10 s |' in tables('rudder_controller')
    cfg = ControlConfig.from_params({'controller': 'bang', 'bang.tau_max': 2.0})
    assert cfg.bang == BangConfig(tau_max=2.0) and cfg.check() is None
    ctl = RudderController(cfg)
    decisions, events = replay(ctl, deliveries())
    assert ctl.turns == len(events) > 20
    assert {d[0] for d in decisions} == {None, 0.0, 1.0}          # left turns only
    assert all(e['tau'] < 2.0 for e in events)
    assert ctl.counters()['late_images'] > 0           # the synchroniser is the same


def test_a_new_policy_flies_in_the_in_process_engine(bang):
    from delfly_avoid.sim.lockstep import fly, FlightConfig
    f = fly(FlightConfig(room='plain', seed=9, duration=6.0,
                         control={'controller': 'bang', 'bang.tau_max': 3.0}))
    assert f.turns and all(t['direction'] == 'left' for t in f.turns)
    assert max(f.rows['command']) == 1.0 and min(f.rows['command']) == 0.0


def test_unknown_and_duplicate_policies_are_refused(bang):
    with pytest.raises(ValueError, match='registered already'):
        register(BANG)
    with pytest.raises(ValueError, match='shipped'):
        unregister('paper')
    assert 'controller must be one of' in ControlConfig(controller='nope').check()


# ------------------------------------------------------------------- behaviour unchanged
RECORDED = json.load(open(PATH))


@pytest.mark.parametrize('room, controller', FLIGHTS)
def test_the_lockstep_flights_are_the_recorded_ones(room, controller):
    got = json.loads(json.dumps(record(room, controller)))      # NaN/tuples as in the file
    want = RECORDED[f'{room}/{controller}']
    assert got['turns'] == want['turns'] and got['collisions'] == want['collisions']
    assert got['commands'] == want['commands'] and got['summary'] == want['summary']


def test_the_batch_table_of_the_recorded_flights_is_the_recorded_one():
    assert batch_table(RECORDED) == RECORDED['batch_table']
    assert len(RECORDED['batch_table']) == 2 + 3 * 3


def test_the_recorded_streams_hold_turns_of_both_policies():
    flights = {k: v for k, v in RECORDED.items() if '/' in k}
    assert sum(len(v['turns']) for k, v in flights.items() if k.endswith('/paper')) >= 5
    assert sum(len(v['turns']) for k, v in flights.items() if k.endswith('/adaptive')) >= 10
    assert len({v['commands'] for v in flights.values()}) == len(flights) == 6


# ------------------------------------------------------------------------------- layers
NODE_LAYER = ('delfly_avoid.base.params', 'delfly_avoid.nodes', 'delfly_avoid.tools')


def imports_of(path, package):
    """Return the absolute module names one module imports."""
    tree = ast.parse(open(path, encoding='utf-8').read())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')[:len(package.split('.')) - node.level + 1]
                mod = '.'.join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out += [mod] + [f'{mod}.{a.name}' for a in node.names]
    return out


def core_modules():
    """Yield (path, package) of every module outside the node layer."""
    top = os.path.join(ROOT, 'delfly_avoid')
    for folder, _dirs, files in os.walk(top):
        rel = os.path.relpath(folder, ROOT).replace(os.sep, '.')
        if rel.startswith(('delfly_avoid.nodes', 'delfly_avoid.tools')):
            continue
        for name in files:
            if name.endswith('.py') and not (rel == 'delfly_avoid' and name == 'params.py'):
                yield os.path.join(folder, name), rel


def test_no_core_imports_the_node_layer():
    walked, bad = 0, []
    for path, package in core_modules():
        walked += 1
        for mod in imports_of(path, package):
            if mod.startswith(NODE_LAYER) or mod.split('.')[0] == 'rclpy':
                bad.append((os.path.relpath(path, ROOT), mod))
    assert walked > 30 and not bad, bad


def test_the_walk_sees_a_relative_import_of_the_node_layer():
    here = os.path.join(ROOT, 'delfly_avoid', 'sim')
    src = 'from ..base import params as P\nfrom ..nodes.common import run\n'
    path = os.path.join(os.environ.get('TMPDIR', '/tmp'), f'walk_{os.getpid()}.py')
    with open(path, 'w') as f:
        f.write(src)
    try:
        got = imports_of(path, 'delfly_avoid.sim')
    finally:
        os.remove(path)
    assert 'delfly_avoid.base.params' in got and 'delfly_avoid.nodes.common' in got
    assert os.path.isdir(here)


def owners():
    """Return [(node, prefix, config class)]: the node rows each core's dataclass owns."""
    from delfly_avoid.control import registry
    from delfly_avoid.link.mavlink import LinkConfig
    from delfly_avoid.vision.optic_flow import FlowConfig
    from delfly_avoid.sim.lockstep import FlightConfig
    from delfly_avoid.sim.vehicle import VehicleConfig
    from delfly_avoid.vision.textons import TextonConfig
    out = [('texton_entropy', '', TextonConfig), ('optic_flow', '', FlowConfig),
           ('rudder_controller', '', ControlConfig), ('mavlink_bridge', '', LinkConfig),
           ('delfly_sim', '', VehicleConfig), ('delfly_sim', '', FlightConfig)]
    return out + [('rudder_controller', f'{n}.', p.config) for n, p in registry.POLICIES.items()]


@pytest.mark.parametrize('node, prefix, cls', owners(), ids=lambda v: getattr(v, '__name__', v))
def test_every_default_a_core_owns_is_defined_there(node, prefix, cls):
    names = {f.name for f in fields(cls)}
    rows = {p.name[len(prefix):]: p for p in P.NODES[node] if p.name.startswith(prefix)}
    shared = [n for n in rows if n in names]
    assert shared, (node, cls)
    for name in shared:
        assert rows[name].default == field_default(cls, name), (node, name)
    if prefix:                              # every field of a policy's config is a row
        # the paper's turn_sequence; the adaptive plug-ins' own values (their rows below)
        derived = {'turn_commands', 'turn_durations', 'plugins'}
        assert names - derived <= set(rows), (cls, names - set(rows))
    plugins = getattr(cls(), 'plugins', None) if prefix else None
    for name, own in (plugins or {}).items():      # each plug-in's values are its rows
        mine = {k[len(name) + 1:]: p for k, p in rows.items() if k.startswith(name + '.')}
        assert vars(own) == {k: p.default for k, p in mine.items()}, (cls, name)


def test_the_digest_of_a_stream_is_stable():
    assert digest([1, 'a']) == digest([1, 'a']) != digest(['a', 1])
