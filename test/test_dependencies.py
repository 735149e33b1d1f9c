# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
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
       'rcl_interfaces', 'rosgraph_msgs', 'builtin_interfaces', 'ament_index_python'}
# needed at run time though no module of ours imports it: pymavlink opens serial radios
# (/dev/ttyUSB0) with pyserial
INDIRECT = {'python3-serial'}


def imported_modules():
    """Return {top-level module: first file importing it} over delfly_avoid/."""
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
                    found.setdefault(n.split('.')[0], os.path.relpath(path, ROOT))
    return found


def declared():
    package = pytest.importorskip('catkin_pkg.package')
    pkg = package.parse_package(os.path.join(ROOT, 'package.xml'))
    return ({d.name for d in pkg.exec_depends}, {d.name for d in pkg.test_depends})


def test_every_imported_module_is_declared_under_its_rosdep_key():
    exec_deps, _ = declared()
    missing, unknown = [], []
    for mod, where in sorted(imported_modules().items()):
        if mod in sys.stdlib_module_names or mod == 'delfly_avoid':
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
