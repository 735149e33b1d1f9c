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

"""package.xml declares, under its Jazzy rosdep key, every module the package imports."""

import ast
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# import name -> rosdep key (rosdistro rosdep/python.yaml, base.yaml); ROS packages: own name
KEYS = {
    'numpy': 'python3-numpy', 'cv2': 'python3-opencv', 'yaml': 'python3-yaml',
    'pymavlink': 'python3-pymavlink-pip', 'rosbags': 'python3-rosbags-pip',
    'matplotlib': 'python3-matplotlib', 'skimage': 'python3-skimage',
    'sklearn': 'python3-sklearn', 'scipy': 'python3-scipy', 'tqdm': 'python3-tqdm',
    'serial': 'python3-serial', 'psutil': 'python3-psutil',
}
ROS = {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'diagnostic_msgs',
       'rcl_interfaces', 'rosgraph_msgs', 'builtin_interfaces', 'ament_index_python',
       'nav_msgs', 'visualization_msgs'}
# needed at run time though no module of ours imports it: pymavlink opens serial radios
# (/dev/ttyUSB0) with pyserial
INDIRECT = {'python3-serial'}
# the `tune` extra of setup.py: rosdistro has no rosdep key for these, so they are never in
# package.xml, and only the tuner imports them
OPTIONAL = {'optuna', 'dask', 'distributed'}
TUNER = {os.path.join('delfly_avoid', 'tools', 'tuning.py'),
         os.path.join('delfly_avoid', 'runs', 'jobs.py'),
         os.path.join('delfly_avoid', 'runs', 'cluster.py'),
         os.path.join('delfly_avoid', 'tools', 'tune_controller.py')}


def imported_modules(every=False):
    """Return {top-level module: first file importing it} (every: all files) over delfly_avoid/."""
    found = {}
    for dirpath, _dirs, files in os.walk(os.path.join(ROOT, 'delfly_avoid')):
        for f in files:
            if not f.endswith('.py'):
                continue
            path = os.path.join(dirpath, f)
            for node in ast.walk(ast.parse(open(path, encoding='utf-8').read())):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module]
                else:
                    continue
                for n in names:
                    where = os.path.relpath(path, ROOT)
                    if every:
                        found.setdefault(n.split('.')[0], set()).add(where)
                    else:
                        found.setdefault(n.split('.')[0], where)
    return found


def declared():
    package = pytest.importorskip('catkin_pkg.package')
    pkg = package.parse_package(os.path.join(ROOT, 'package.xml'))
    return ({d.name for d in pkg.exec_depends}, {d.name for d in pkg.test_depends})


def test_every_imported_module_is_declared_under_its_rosdep_key():
    exec_deps, _ = declared()
    missing, unknown = [], []
    for mod, where in sorted(imported_modules().items()):
        if mod in sys.stdlib_module_names or mod == 'delfly_avoid' or mod in OPTIONAL:
            continue
        key = mod if mod in ROS else KEYS.get(mod)
        if key is None:
            unknown.append(f'{mod} ({where}): give it a rosdep key in KEYS')
        elif key not in exec_deps:
            missing.append(f'{key} (imported as {mod} in {where})')
    missing += sorted(INDIRECT - exec_deps)
    assert not unknown, unknown
    assert not missing, f'package.xml lacks exec_depend {missing}'


def test_no_made_up_rosdep_keys():
    """`python3-pymavlink` is not a rosdep key (rosdistro has python3-pymavlink-pip)."""
    exec_deps, test_deps = declared()
    assert 'python3-pymavlink' not in exec_deps | test_deps
    known = set(KEYS.values()) | ROS | {'launch', 'launch_ros'}      # the launch files
    assert exec_deps <= known, exec_deps - known
    assert {'python3-pytest', 'ament_flake8', 'ament_pep257'} <= test_deps


def test_the_tuners_extra_stays_out_of_package_xml_and_out_of_the_nodes():
    """optuna, dask, distributed: the `tune` extra, imported by the tuner alone."""
    exec_deps, test_deps = declared()
    assert not {d for d in exec_deps | test_deps if any(o in d for o in OPTIONAL)}
    files = imported_modules(every=True)
    for mod in OPTIONAL:
        assert files.get(mod, set()) <= TUNER, (mod, files.get(mod))
    # and the tuner's core is imported by the tuner only, never by a node or the simulator
    users = set()
    for dirpath, _dirs, names in os.walk(os.path.join(ROOT, 'delfly_avoid')):
        for f in names:
            path = os.path.join(dirpath, f)
            if f.endswith('.py') and 'tuning' in open(path, encoding='utf-8').read():
                for node in ast.walk(ast.parse(open(path, encoding='utf-8').read())):
                    if isinstance(node, ast.ImportFrom) and (
                            node.module == 'tuning' or (node.module or '').endswith('.tuning')
                            or any(a.name == 'tuning' for a in node.names)):
                        users.add(os.path.relpath(path, ROOT))
    assert users <= TUNER, users
    setup = open(os.path.join(ROOT, 'setup.py'), encoding='utf-8').read()
    assert "extras_require={'tune': ['optuna" in setup
