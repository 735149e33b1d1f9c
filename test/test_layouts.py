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

"""The RViz and Foxglove layouts parse, name only topics the nodes publish, are installed."""

import json
import os
import subprocess

from delfly_avoid import topics as T
from harness import exe_path, ros_env
import pytest
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RVIZ = os.path.join('config', 'rviz', 'delfly_avoid.rviz')
FOXGLOVE = os.path.join('config', 'foxglove', 'delfly_avoid.json')
# what some node of the package publishes
PUBLISHED = {'/' + topic.lstrip('/') for rows in T.NODE_TOPICS.values()
             for d, topic, _k, _t in rows if d == 'pub'}


def rviz_topics(doc):
    """Return every display's topic in an RViz config, and the displays' classes."""
    displays = doc['Visualization Manager']['Displays']
    return [d['Topic']['Value'] for d in displays if 'Topic' in d], \
        {d['Class'] for d in displays}


def foxglove_topics(doc):
    """Return every topic a Foxglove layout's panels read."""
    found = []
    for panel, config in doc['configById'].items():
        kind = panel.split('!')[0]
        if kind == 'Image':
            found.append(config['imageMode']['imageTopic'])
        elif kind == '3D':
            found += list(config['topics'])
        elif kind == 'Plot':
            found += [p['value'].split('.')[0] for p in config['paths']]
        elif kind == 'RawMessages':
            found.append(config['topicPath'].split('.')[0])
    return found


def panels(tree):
    """Return the panel ids a Foxglove layout tree places."""
    if isinstance(tree, str):
        return {tree}
    return panels(tree['first']) | panels(tree['second'])


def test_the_rviz_config_shows_the_overlay_room_path_and_pose():
    with open(os.path.join(ROOT, RVIZ)) as f:
        doc = yaml.safe_load(f)
    topics, classes = rviz_topics(doc)
    assert set(topics) == {'/optic_flow/overlay', '/sim/room', '/sim/path', '/sim/pose',
                           '/sim/collision_markers'}
    assert set(topics) <= PUBLISHED
    assert doc['Visualization Manager']['Global Options']['Fixed Frame'] == T.FIXED_FRAME
    assert {'rviz_default_plugins/Image', 'rviz_default_plugins/MarkerArray',
            'rviz_default_plugins/Path', 'rviz_default_plugins/Pose'} <= classes


def test_the_foxglove_layout_shows_the_overlay_room_path_and_cue_plots():
    with open(os.path.join(ROOT, FOXGLOVE)) as f:
        doc = json.load(f)
    topics = foxglove_topics(doc)
    assert set(topics) <= PUBLISHED, set(topics) - PUBLISHED
    assert {'/optic_flow/overlay', '/sim/room', '/sim/path', '/optic_flow/cues',
            '/appearance/cues', '/rudder/command'} <= set(topics)
    assert panels(doc['layout']) == set(doc['configById'])    # every panel placed, once
    for panel, config in doc['configById'].items():
        if panel.startswith('Plot!'):
            for p in config['paths']:       # each plotted field is a field the topic has
                topic, _, field = p['value'].partition('.')
                kind = {t: k for rows in T.NODE_TOPICS.values()
                        for _d, t, k, _x in rows}[topic.lstrip('/')]
                if kind.endswith('Vector3Stamped'):
                    assert field in dict(T.FIELDS[topic.lstrip('/')]), p
                else:
                    assert field == 'data', p


@pytest.mark.parametrize('layout', [RVIZ, FOXGLOVE])
def test_the_layouts_are_installed(layout):
    from ament_index_python.packages import get_package_share_directory
    installed = os.path.join(get_package_share_directory('delfly_avoid'), layout)
    with open(installed, 'rb') as a, open(os.path.join(ROOT, layout), 'rb') as b:
        assert a.read() == b.read()


@pytest.mark.parametrize('node', ['optic_flow', 'texton_entropy', 'rudder_controller',
                                  'delfly_sim', 'bag_recorder'])
def test_every_node_says_what_its_topics_hold_in_its_help(node):
    done = subprocess.run([exe_path(node), '--help'], env=ros_env(), capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    for _d, topic, _kind, _text in T.NODE_TOPICS.get(node, ()):
        assert topic in done.stdout
        for field, meaning in T.FIELDS.get(topic, ()):
            assert f'{field} = {meaning}' in done.stdout
    if node == 'bag_recorder':
        assert '--recover' in done.stdout
