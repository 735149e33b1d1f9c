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

"""config/delfly_avoid.yaml and the code's defaults are one definition."""

import os

from delfly_avoid.base import params as P
from delfly_avoid.base.spec import validate
from delfly_avoid.control import LITERAL
from delfly_avoid.tools import write_config
from delfly_avoid.vision.lens import LENSES
import pytest
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, 'config', 'delfly_avoid.yaml')


def flat(values, prefix=''):
    """Return a params-file mapping with nested keys as ROS 2 names them (a.b)."""
    out = {}
    for k, v in values.items():
        if isinstance(v, dict):
            out.update(flat(v, f'{prefix}{k}.'))
        else:
            out[f'{prefix}{k}'] = v
    return out


def test_yaml_holds_every_default_with_its_type():
    doc = yaml.safe_load(open(CONFIG, encoding='utf-8'))
    assert set(doc) == {f'/**/{n}' for n in P.NODES}             # any namespace
    for node, specs in P.NODES.items():
        values = flat(doc[f'/**/{node}']['ros__parameters'])
        assert set(values) == {s.name for s in specs}, node
        for s in specs:
            assert values[s.name] == s.default and type(values[s.name]) is type(s.default), \
                (node, s.name)


def test_yaml_is_what_the_generator_writes():
    assert open(CONFIG, encoding='utf-8').read() == write_config.render()
    for on in (True, False):
        path = os.path.join(os.path.dirname(CONFIG), 'lockstep', f'{str(on).lower()}.yaml')
        assert open(path, encoding='utf-8').read() == write_config.render_lockstep(on)
    for lens in LENSES:
        path = os.path.join(os.path.dirname(CONFIG), 'lens', f'{lens}.yaml')
        assert open(path, encoding='utf-8').read() == write_config.render_lens(lens)


def test_a_lens_file_sets_each_node_what_the_lens_says():
    for lens, values in LENSES.items():
        path = os.path.join(os.path.dirname(CONFIG), 'lens', f'{lens}.yaml')
        doc = yaml.safe_load(open(path, encoding='utf-8'))
        # the renderer and the optic flow see the same lens; the controller its field
        sim, flow = (doc[f'/**/{n}']['ros__parameters'] for n in ('delfly_sim', 'optic_flow'))
        assert flow == values
        assert sim == {k: values[k] for k in ('fov_horizontal_deg', 'lens_model')}
        assert doc['/**/rudder_controller']['ros__parameters'] == {
            'fov_horizontal_deg': values['fov_horizontal_deg']}
        # each is a parameter the node has, and a value it takes
        for key, section in doc.items():
            node = key.rsplit('/', 1)[1]
            for name, value in section['ros__parameters'].items():
                assert validate(P.spec(node, name), value) is None, (node, name)


@pytest.mark.parametrize('node', sorted(P.NODES))
def test_defaults_validate_and_are_typed(node):
    for s in P.NODES[node]:
        assert P.validate(s, s.default) is None, (node, s.name)
        assert s.description
        if s.kind in (int, float):
            assert s.lo is not None and s.hi is not None, (node, s.name)


def test_paper_defaults():
    assert P.defaults('texton_entropy')['rate_hz'] == 13.0
    assert P.defaults('texton_entropy')['samples'] == 100
    assert P.defaults('optic_flow')['fov_horizontal_deg'] == 61.3
    c = P.defaults('rudder_controller')
    # tau_max and entropy_threshold are calibrated (next test); the paper's literal ones are
    # in paper_literal.yaml
    assert (c['paper.tau_sigma_max'], c['paper.yaw_rate_gate_deg_s']) == (2.0, 12.0)
    assert c['paper.turn_sequence'] == [-0.8, 1.5]
    assert LITERAL == {'tau_max': 2.0, 'tau_sigma_max': 2.0, 'entropy_threshold': 2.2,
                       'yaw_rate_gate_deg_s': 12.0, 'turn_sequence': [-0.8, 1.5]}


def test_paper_literal_yaml_selects_the_papers_controller_with_its_literal_thresholds():
    doc = yaml.safe_load(open(os.path.join(ROOT, 'config', 'paper_literal.yaml')))
    assert doc['/**/rudder_controller']['ros__parameters'] == {
        'controller': 'paper', 'paper': LITERAL}


def test_the_entropy_threshold_default_is_the_default_dictionarys_calibration():
    """A dictionary and its threshold travel together: the default is the record's value."""
    from delfly_avoid.vision.textons import default_dictionary_path, TextonDictionary
    record = TextonDictionary.load(default_dictionary_path()).calibration
    assert record is not None, 'run evaluate_cues --calibrate --in-place on the default'
    c = P.defaults('rudder_controller')
    for name in ('tau_max', 'tau_sigma_max', 'entropy_threshold'):
        assert c[f'paper.{name}'] == pytest.approx(record['thresholds'][name], abs=5e-4), name
        assert record['paper_thresholds'][name] == LITERAL[name]
    assert record['dictionary_sources'] == \
        TextonDictionary.load(default_dictionary_path()).made_by['sources']


def test_validation_reasons():
    rate = P.spec('texton_entropy', 'rate_hz')
    assert 'below the minimum' in P.validate(rate, 0.0)
    assert 'expected float' in P.validate(rate, 'x')
    assert 'not a finite' in P.validate(rate, float('nan'))
    assert 'odd' in P.validate(P.spec('optic_flow', 'window_size'), 20)
    assert P.validate(P.spec('mavlink_bridge', 'connection'), 'udpout:127.0.0.1:14550') is None
    assert P.validate(P.spec('mavlink_bridge', 'connection'), 'http://x') is not None


def test_the_params_file_applies_in_a_namespace(tmp_path):
    """`-r __ns:=/delfly --params-file config/delfly_avoid.yaml`: the file's values hold."""
    from harness import NodeProcess, RosTester
    changed = tmp_path / 'params.yaml'
    text = open(CONFIG, encoding='utf-8').read()
    assert text.count('    rate_hz: 13.0\n') == 1
    paper = text.index('    paper:\n')               # the paper policy's section
    value = P.defaults('rudder_controller')['paper.entropy_threshold']
    old = f'      entropy_threshold: {value}\n'
    at = text.index(old, paper)
    text = text[:at] + '      entropy_threshold: 1.5\n' + text[at + len(old):]
    changed.write_text(text.replace('    rate_hz: 13.0\n', '    rate_hz: 7.0\n'))
    with RosTester('ns_test') as tester, \
            NodeProcess('texton_entropy', namespace='/delfly', params_file=str(changed)), \
            NodeProcess('rudder_controller', namespace='/delfly', params_file=str(changed)):
        got = tester.get_parameters('/delfly/texton_entropy', ['rate_hz', 'samples'])
        assert got == {'rate_hz': 7.0, 'samples': 100}
        got = tester.get_parameters('/delfly/rudder_controller',
                                    ['paper.entropy_threshold', 'rate_hz'])
        assert got == {'paper.entropy_threshold': 1.5, 'rate_hz': 10.0}


@pytest.mark.faults
def test_inputs_are_bounded_and_quoted_briefly():
    conn = P.spec('mavlink_bridge', 'connection')
    reason = P.validate(conn, '/dev/' + 'x' * 1000000)           # a 1 MB serial path
    assert 'more than the 256' in reason and len(reason) < 200
    reason = P.validate(conn, 'http://' + 'y' * 5000)
    assert reason is not None
    path = P.spec('texton_entropy', 'dictionary')
    assert 'more than the 4096' in P.validate(path, 'z' * 5000)
    assert len(P.validate(path, '/no/such/' + 'q' * 3000)) < 200
    from delfly_avoid.base.configs import quote
    assert len(quote('e' * 5000)) < 150


def test_two_vehicles_side_by_side_follow_only_their_own_camera():
    """Two namespaced pipelines in one domain: each rudder follows its own camera only."""
    import numpy as np
    from harness import image_msg, NodeProcess, RosTester
    from rclpy.qos import qos_profile_sensor_data
    from geometry_msgs.msg import Vector3Stamped
    uniform = np.full((120, 160), 90, np.uint8)                  # TMG 0 bits: turn
    textured = (np.random.default_rng(1).random((120, 160)) * 255).astype(np.uint8)
    only_appearance = {'use_optic_flow': False, 'controller': 'paper'}
    with RosTester('two_vehicles') as tester:
        cmd = {v: tester.collect(f'/{v}/rudder/command', Vector3Stamped) for v in ('v1', 'v2')}
        procs = [NodeProcess(exe, namespace=f'/{v}', params=params)
                 for v in ('v1', 'v2') for exe, params in
                 (('texton_entropy', {}), ('rudder_controller', only_appearance))]
        try:
            def frame(vehicle, img):
                # stamped now: the controller judges staleness by the images' stamps
                tester.publish(f'/{vehicle}/camera/image_raw', image_msg(img, tester.now()),
                               qos_profile_sensor_data)
            # v1 sees a uniform view: its rudder turns; v2 has no camera: it sends nothing
            assert tester.until(lambda: frame('v1', uniform),
                                lambda: -0.8 in [round(c, 3) for c in cmd['v1'].values()],
                                30), [p.output() for p in procs]
            assert len(cmd['v2']) == 0
            # v2 sees texture: it flies straight; v1's camera stops: it goes quiet
            assert tester.until(lambda: frame('v2', textured),
                                lambda: 0.0 in cmd['v2'].values(), 30)
            assert set(cmd['v2'].values()) == {0.0}
            assert all(p.alive() for p in procs)
        finally:
            for p in procs:
                p.__exit__()
