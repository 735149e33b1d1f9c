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
The launch files against the system description, parsed and evaluated, not run.

ROS 2 launch cannot be installed here, so the public Jazzy API the launch files use is
stood in for by recording stubs: exactly the names the files may use (LaunchDescription,
DeclareLaunchArgument, LaunchConfiguration, PathJoinSubstitution, EqualsSubstitution,
UnlessCondition, TimerAction, Shutdown, launch_ros.actions.Node). A name outside that list
fails the import, and every stub refuses the arguments that Jazzy's first launch release (3.4.x)
and launch_ros 0.26 refuse: a substitution list holds only text and substitutions, no
list nested in it. On a real Jazzy install the real modules are used.
"""

import ast
import importlib.util
import os
import sys
import types

from delfly_avoid import system
from delfly_avoid.control import config as control_config
from delfly_avoid.sim import system as sim_system
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# launch_ros, not launch: the repository's own launch/ folder would pass for a package
REAL_LAUNCH = importlib.util.find_spec('launch_ros') is not None
PUBLIC = {
    'launch': {'LaunchDescription'},
    'launch.actions': {'DeclareLaunchArgument', 'TimerAction', 'Shutdown'},
    'launch.substitutions': {'LaunchConfiguration', 'PathJoinSubstitution',
                             'EqualsSubstitution'},
    'launch.conditions': {'UnlessCondition'},
    'launch_ros.actions': {'Node'},
    'ament_index_python.packages': {'get_package_share_directory'},
    'delfly_avoid': {'system'},
    'delfly_avoid.sim': {'system'},
    'os': None,
}


def normalize_to_list_of_substitutions(subs):
    """
    Normalize as Jazzy's first launch release (3.4) does.

    A str, a substitution, or an iterable of str and substitutions; anything else inside,
    a list nested in the list among them, is refused with 3.4's own TypeError.
    """
    def normalize(x):
        if isinstance(x, (str, Substitution)):
            return x
        raise TypeError(f"Failed to normalize given item of type '{type(x)}', when only "
                        "'str' or 'launch.Substitution' were expected.")
    if isinstance(subs, (str, Substitution)):
        return [subs]
    return [normalize(y) for y in subs]


class Recorded:
    """A stub action or substitution that keeps its arguments, checked as 3.4 would."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs
        self.check()

    def check(self):
        """Refuse what the Jazzy 3.4 / launch_ros 0.26 class would refuse."""
        name = type(self).__name__
        if name == 'PathJoinSubstitution':
            normalize_to_list_of_substitutions(self.args[0])
        elif name in ('LaunchConfiguration', 'EqualsSubstitution'):
            for arg in self.args:
                normalize_to_list_of_substitutions(arg)
        elif name == 'DeclareLaunchArgument':
            if self.kwargs.get('default_value') is not None:
                normalize_to_list_of_substitutions(self.kwargs['default_value'])
        elif name == 'TimerAction':
            period = self.kwargs['period']
            if not isinstance(period, (int, float)):
                normalize_to_list_of_substitutions(period)
        elif name == 'Node':
            for param in self.kwargs.get('parameters', []):
                if isinstance(param, dict):
                    for value in param.values():
                        if isinstance(value, (list, tuple)):
                            normalize_to_list_of_substitutions(value)
                else:                   # a parameter file: its path's substitutions
                    normalize_to_list_of_substitutions(param)
            for source, target in self.kwargs.get('remappings', []):
                normalize_to_list_of_substitutions(source)
                normalize_to_list_of_substitutions(target)
            if not isinstance(self.kwargs.get('respawn', False), bool):
                normalize_to_list_of_substitutions(self.kwargs['respawn'])
            if not isinstance(self.kwargs.get('respawn_delay', 0.0), (int, float)):
                raise TypeError('respawn_delay is a float in launch 3.4')

    def __eq__(self, other):
        return (type(self) is type(other) and self.args == other.args
                and self.kwargs == other.kwargs)

    def __repr__(self):
        return f'{type(self).__name__}{self.args}'


class Substitution(Recorded):
    """A stub launch.Substitution."""


def stub_modules():
    mods = {}
    for mod, names in PUBLIC.items():
        if names is None or mod.startswith(('ament_index', 'delfly_avoid')):
            continue
        m = types.ModuleType(mod)
        for n in names:
            base = Substitution if mod == 'launch.substitutions' else Recorded
            setattr(m, n, type(n, (base,), {}))
        mods[mod] = m
    mods['launch_ros'] = types.ModuleType('launch_ros')
    return mods


def load(name, monkeypatch):
    if not REAL_LAUNCH:                                       # no ROS launch here: stubs
        for mod, m in stub_modules().items():
            monkeypatch.setitem(sys.modules, mod, m)
    path = os.path.join(ROOT, 'launch', name)
    spec = importlib.util.spec_from_file_location(name.replace('.', '_'), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


@pytest.mark.parametrize('name', ['ground_station.launch.py', 'sim.launch.py'])
def test_launch_files_import_only_the_public_jazzy_api(name):
    tree = ast.parse(open(os.path.join(ROOT, 'launch', name), encoding='utf-8').read())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            allowed = PUBLIC.get(node.module)
            assert allowed is not None, node.module
            assert {a.name for a in node.names} <= allowed, (node.module, node.names)
        elif isinstance(node, ast.Import):
            assert all(a.name in PUBLIC for a in node.names)


def entities(ld):
    actions = ld.args[0]
    declared = {a.args[0]: a.kwargs['default_value'] for a in actions
                if type(a).__name__ == 'DeclareLaunchArgument'}
    nodes = [a for a in actions if type(a).__name__ == 'Node']
    return actions, declared, nodes


def used_arguments(obj):
    """Every LaunchConfiguration name inside a structure of stubs, dicts and lists."""
    if type(obj).__name__ == 'LaunchConfiguration':
        return {obj.args[0]}
    if isinstance(obj, dict):
        return set().union(*(used_arguments(v) for v in obj.values())) if obj else set()
    if isinstance(obj, (list, tuple)):
        return set().union(*(used_arguments(v) for v in obj)) if obj else set()
    if isinstance(obj, Recorded):
        return used_arguments(list(obj.args) + list(obj.kwargs.values()))
    return set()


@pytest.mark.skipif(REAL_LAUNCH, reason='the stubs stand in only where launch is absent')
def test_ground_station_launch_is_the_system_description(monkeypatch):
    ld = load('ground_station.launch.py', monkeypatch)
    _, declared, nodes = entities(ld)
    specs = system.ground_station()
    assert [n.kwargs['executable'] for n in nodes] == [s.executable for s in specs]
    assert set(declared) == set(system.GROUND_STATION_ARGUMENTS)
    assert declared['params_file'].endswith(os.path.join('config', 'delfly_avoid.yaml'))
    assert declared['connection'] == 'udpout:127.0.0.1:14550'
    for node, spec in zip(nodes, specs):
        k = node.kwargs
        assert (k['package'], k['name']) == ('delfly_avoid', spec.name)
        assert k['namespace'].args == ('namespace',)
        params = k['parameters']
        assert params[0].args == ('params_file',) and params[1] == spec.parameters
        assert {p: c.args[0] for p, c in params[2].items()} == spec.launch_parameters
        remaps = {src: (dst.args[0] if isinstance(dst, Recorded) else dst)
                  for src, dst in k['remappings']}
        assert remaps == dict(spec.remappings) | dict(spec.launch_remappings)
        assert used_arguments(k) <= set(declared), used_arguments(k) - set(declared)
    bridge = nodes[-1].kwargs['parameters'][2]
    assert {p: c.args[0] for p, c in bridge.items()} == {
        'use_sim_time': 'use_sim_time', 'connection': 'connection', 'baudrate': 'baudrate'}
    for node in nodes[:3]:              # camera_source, texton_entropy, optic_flow
        assert dict(node.kwargs['remappings'])['camera/image_raw'].args == ('camera_topic',)
    # camera_source runs when `camera` names a source: camera:=/dev/video0
    camera = nodes[0].kwargs
    assert camera['executable'] == 'camera_source' and declared['camera'] == ''
    assert {p: c.args[0] for p, c in camera['parameters'][2].items()} == {
        'use_sim_time': 'use_sim_time', 'source': 'camera'}
    cond = camera['condition']
    assert type(cond).__name__ == 'UnlessCondition'
    assert cond.args[0].args[0].args == ('camera',) and cond.args[0].args[1] == ''
    assert all(n.kwargs['condition'] is None for n in nodes[1:])
    # every node is started again when it dies, unless respawn:=false
    assert declared['respawn'] == 'true'
    assert all(n.kwargs['respawn'].args == ('respawn',) and
               n.kwargs['respawn_delay'] == system.RESPAWN_DELAY_S for n in nodes)


@pytest.mark.skipif(REAL_LAUNCH, reason='the stubs stand in only where launch is absent')
def test_sim_launch_is_the_system_description(monkeypatch):
    ld = load('sim.launch.py', monkeypatch)
    actions, declared, nodes = entities(ld)
    specs = sim_system.simulation()
    assert [n.kwargs['executable'] for n in nodes] == [s.executable for s in specs]
    assert set(declared) == set(sim_system.SIM_ARGUMENTS)
    for node, spec in zip(nodes, specs):
        k = node.kwargs
        assert {p: c.args[0] for p, c in k['parameters'][5].items()} == \
            spec.launch_parameters
        cues, lens, lockstep = k['parameters'][1], k['parameters'][2], k['parameters'][4]
        # config/cues/<cues>.yaml, config/lens/<lens>.yaml and
        # config/lockstep/<lockstep>.yaml, as flat lists
        assert cues[0].endswith(os.path.join('config', 'cues', ''))
        assert cues[1].args == ('cues',) and cues[2] == '.yaml'
        assert lens[0].endswith(os.path.join('config', 'lens', ''))
        assert lens[1].args == ('lens',) and lens[2] == '.yaml'
        assert lockstep[0].endswith(os.path.join('config', 'lockstep', ''))
        assert lockstep[1].args == ('lockstep',) and lockstep[2] == '.yaml'
        assert used_arguments(k) <= set(declared)
        # controller and bridge only under a cue selection that has them
        assert (k['condition'] is not None) == bool(spec.cues), spec.executable
    cond = nodes[3].kwargs['condition']
    assert type(cond).__name__ == 'UnlessCondition'
    assert cond.args[0].args[0].args == ('cues',) and cond.args[0].args[1] == 'none'
    timer = [a for a in actions if type(a).__name__ == 'TimerAction']
    assert len(timer) == 1 and timer[0].kwargs['period'].args == ('duration',)


def test_the_stand_ins_refuse_a_list_nested_in_a_substitution_list(monkeypatch):
    """What the real launch 3.4 refused in sim.launch.py, the stand-ins refuse too."""
    mods = stub_modules()
    join = mods['launch.substitutions'].LaunchConfiguration
    path = mods['launch.substitutions'].PathJoinSubstitution
    with pytest.raises(TypeError, match="Failed to normalize given item of type '<class 'list'>'"):
        path(['/share', 'config', 'cues', [join('cues'), '.yaml']])
    path(['/share', 'config', 'cues', join('cues')])              # flat: accepted
    node = mods['launch_ros.actions'].Node
    with pytest.raises(TypeError, match='Failed to normalize'):
        node(package='p', executable='e', parameters=[['/a/', [join('cues'), '.yaml']]])
    node(package='p', executable='e', parameters=[['/a/', join('cues'), '.yaml'], {'x': 1}])


def test_every_cue_selection_has_its_params_file_and_the_old_names_still_work(capsys):
    import yaml
    from delfly_avoid.tools import batch, demo
    names = {**{n: n for n in control_config.CUES}, **control_config.OLD_CUES}
    for name, new in names.items():
        doc = yaml.safe_load(open(os.path.join(ROOT, 'config', 'cues', f'{name}.yaml')))
        assert doc['/**/rudder_controller']['ros__parameters'] == (control_config.CUES[new] or {})
    assert demo.parser().parse_args([]).cues == 'both'
    assert 'warning' not in capsys.readouterr().err
    assert demo.parser().parse_args(['--rule', 'paper']).cues == 'both'
    err = capsys.readouterr().err
    assert '--rule is now --cues' in err and "'paper' is now 'both'" in err
    assert batch.parser().parse_args(['--rules', 'paper', 'none']).cues == ['both', 'none']
    assert batch.parser().parse_args([]).cues == list(control_config.CUES)
    with pytest.warns(FutureWarning, match="'paper' is now 'both'"):
        assert control_config.cue_selection('paper') == 'both'
    with pytest.raises(ValueError, match='no cue selection'):
        control_config.cue_selection('tau')


def test_the_lockstep_files_are_the_demos_lockstep_parameters():
    import yaml
    from delfly_avoid.base.params import defaults
    on = yaml.safe_load(open(os.path.join(ROOT, 'config', 'lockstep', 'true.yaml')))
    off = yaml.safe_load(open(os.path.join(ROOT, 'config', 'lockstep', 'false.yaml')))
    assert off == {'/**': {'ros__parameters': {}}}
    args = {'duration': 30.0, 'seed': 4}
    for spec in sim_system.simulation():
        section = on.get(f'/**/{spec.executable}', {}).get('ros__parameters', {})
        expected = {**on['/**']['ros__parameters'], **section}
        demo_values = sim_system.lockstep(spec.executable, args, 'both')
        assert {k: demo_values[k] for k in expected} == expected, spec.executable
    # the controller waits on texton_entropy's own rate gate
    assert on['/**/rudder_controller']['ros__parameters']['appearance_rate_hz'] == \
        defaults('texton_entropy')['rate_hz']
    none = yaml.safe_load(open(os.path.join(ROOT, 'config', 'cues', 'none.yaml')))
    assert none['/**/delfly_sim']['ros__parameters'] == {
        'lockstep_answer': sim_system.lockstep('delfly_sim', args, 'none')['lockstep_answer']}


def test_the_demo_starts_the_system_description():
    from delfly_avoid.tools import demo
    opts = demo.parser().parse_args(['--room', 'plain', '--seed', '3', '--cues', 'both'])
    plan = dict(demo.plan(opts, '/tmp/out', 14999))
    assert list(plan) == [s.executable for s in sim_system.simulation()]
    # the lens (config/lens/delfly.yaml, as the launch file's lens:=delfly sets it)
    assert plan['rudder_controller'] == {**control_config.CUES['both'], 'fov_horizontal_deg': 61.3}
    assert plan['mavlink_bridge'] == {'connection': 'udpout:127.0.0.1:14999'}
    # the real-time flight lasts its duration after the 2 s the pilot holds the DelFly
    assert plan['delfly_sim'] == {'start_delay': 2.0, 'room': 'plain', 'seed': 3,
                                  'degradation': 0.5, 'stop_after': 62.0,
                                  'mavlink_connection': 'udpin:127.0.0.1:14999',
                                  'fov_horizontal_deg': 61.3, 'lens_model': 'pinhole'}
    wide = dict(demo.plan(demo.parser().parse_args(['--lens', 'wide']), '/tmp/out', 1))
    for node in ('delfly_sim', 'optic_flow'):
        assert wide[node]['fov_horizontal_deg'] == 120.0
        assert wide[node]['lens_model'] == 'equidistant'
    assert wide['rudder_controller']['fov_horizontal_deg'] == 120.0
    assert plan['bag_recorder'] == {'output': '/tmp/out/bag'}
    opts = demo.parser().parse_args(['--cues', 'none'])
    assert [e for e, _ in demo.plan(opts, '/tmp/out', 1)] == [
        'bag_recorder', 'texton_entropy', 'optic_flow', 'delfly_sim']
