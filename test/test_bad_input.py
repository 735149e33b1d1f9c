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
Every tool, given what it cannot take, says so in one line and exits non-zero at once.

Each row runs the installed executable (what ``ros2 run delfly_avoid TOOL`` starts) with
one bad input: exactly one line on stderr naming the culprit, a non-zero exit code, no
traceback, within seconds (nothing is flown or waited for first).
"""

from concurrent.futures import ThreadPoolExecutor
import subprocess
import time

from harness import exe_path, ros_env
import pytest

MISSING = '/no/such/delfly_input'
BAD = [
    # (tool, arguments, what the one line must say)
    ('demo', ['--room', 'offfice'], "no room 'offfice'"),
    ('demo', ['--duration', '-5'], "argument --duration: takes a number above 0, not '-5'"),
    ('demo', ['--duration', '0'], 'argument --duration: takes a number above 0'),
    ('demo', ['--seed', '-1'], "argument --seed: takes a whole number of at least 0, not '-1'"),
    ('demo', ['--set', 'warp=9'], "rudder_controller has no parameter 'warp'"),
    ('batch', ['--duration', '-5'], 'argument --duration: takes a number above 0'),
    ('batch', ['--jobs', '0'], 'argument --jobs: takes a whole number of at least 1'),
    ('batch', ['--seeds', '-3'], '--seeds takes a count N'),
    ('batch', ['--rooms', MISSING + '.json'], f"no room '{MISSING}.json'"),
    ('batch', ['--rooms', 'generated:lab:3'], 'FAMILY one of box, corridor'),
    ('generate_rooms', ['--seeds', 'x', '--out', '{tmp}/r'], '--seeds takes a count'),
    ('train_detector', ['--rooms', 'generated:20000', '--out', '{tmp}/d.json'],
     'is in the test range'),
    ('train_detector', ['--rooms', 'plain', '--horizon', '3', '--far', '2', '--out',
                        '{tmp}/d.json'], '--far must be at least --horizon'),
    ('tune_controller', ['--rooms', 'generated:20000-20004', '--output', '{tmp}/t'],
     'of the generated test range'),
    ('ablation', ['--jobs', '0'], 'argument --jobs: takes a whole number of at least 1'),
    ('ablation', ['--duration', 'nan'], 'argument --duration: takes a number above 0'),
    ('flight_analysis', [MISSING], f"no such file or folder: '{MISSING}'"),
    ('flight_analysis', ['{tmp}'], 'is not a rosbag2 bag'),
    ('flight_analysis', ['{tmp}', '--room', 'offfice'], "no room 'offfice'"),
    ('tune_controller', ['--workers', '0'], 'argument --workers: takes a whole number'),
    ('tune_controller', ['--duration', '-1'], 'argument --duration: takes a number above 0'),
    ('tune_controller', ['--trials', '0'], 'argument --trials: takes a whole number'),
    ('learn_textons', ['--images', MISSING, '-o', 'x.json'],
     f"argument --images: no such file or folder: '{MISSING}'"),
    ('learn_textons', ['--video', MISSING + '.avi', '-o', 'x.json'],
     f"no such file or folder: '{MISSING}.avi'"),
    ('learn_textons', ['--images', '{tmp}', '-o', 'x.json'], 'no images found in'),
    ('learn_textons', ['--builtin', '-o', 'x.json', '-n', '0'], 'argument -n: takes a whole'),
    ('evaluate_cues', ['--out', '{tmp}/o', '--images', MISSING, '--fps', '30',
                       '--contact-frame', '10'], MISSING),
    ('evaluate_cues', ['--out', '{tmp}/o', '--video', MISSING + '.avi',
                       '--contact-time', '3'], MISSING),
    ('evaluate_cues', ['--out', '{tmp}/o', '--bag', MISSING], MISSING),
    ('evaluate_cues', ['--out', '{tmp}/o', '--fps', '0'], 'argument --fps: takes a number'),
    ('camera_source', ['--ros-args', '-p', f'source:={MISSING}.avi'],
     f"no such file or folder: '{MISSING}.avi'"),
    ('camera_source', ['--ros-args', '-p', f'source:={MISSING}/'],
     f"no such file or folder: '{MISSING}/'"),
    ('camera_source', ['--ros-args', '-p', 'source:={tmp}'], 'no images in the folder'),
]


def run(tool, args, tmp):
    cmd = [exe_path(tool)] + [a.replace('{tmp}', tmp) for a in args]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, env=ros_env(), cwd=tmp,
                       timeout=60, stdin=subprocess.DEVNULL)
    return p, time.monotonic() - t0


def test_every_bad_input_is_one_line_and_a_non_zero_exit(tmp_path):
    tmp = str(tmp_path)
    with ThreadPoolExecutor(3) as pool:
        results = list(pool.map(lambda row: run(row[0], row[1], tmp), BAD))
    problems = []
    for (tool, args, says), (p, took) in zip(BAD, results):
        lines = [line for line in p.stderr.splitlines() if line.strip()]
        where = f'{tool} {" ".join(args)}'
        if p.returncode == 0:
            problems.append(f'{where}: exit code 0')
        if 'Traceback' in p.stderr or len(lines) != 1:
            problems.append(f'{where}: {len(lines)} lines on stderr:\n{p.stderr[-1500:]}')
        elif says not in lines[0]:
            problems.append(f'{where}: {lines[0]!r} does not say {says!r}')
        if took > 20.0:
            problems.append(f'{where}: took {took:.0f} s')
    assert not problems, '\n'.join(problems)


@pytest.mark.parametrize('tool', sorted({row[0] for row in BAD}))
def test_help_exits_0(tool, tmp_path):
    if tool == 'camera_source':
        pytest.skip('a node: its options are ROS parameters (docs/nodes.md)')
    p, _ = run(tool, ['--help'], str(tmp_path))
    assert p.returncode == 0 and 'usage:' in p.stdout and tool in p.stdout, p.stderr


DEVELOPER_TOOLS = ('doc_tables', 'write_config', 'results')   # tools/bench/ holds the rest


def test_every_user_tool_is_an_executable_with_one_line_errors():
    """A new tool under tools/ with a main() is a console script, wrapped, and in BAD."""
    import glob
    import os
    import re
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    setup = open(os.path.join(root, 'setup.py'), encoding='utf-8').read()
    scripts = dict(re.findall(r"'(\w+) = (delfly_avoid\.[\w.]+):main'", setup))
    tools = []
    for path in glob.glob(os.path.join(root, 'delfly_avoid', 'tools', '*.py')):
        name = os.path.basename(path)[:-3]
        body = open(path, encoding='utf-8').read()
        if '\ndef main(' in body and not name.startswith(DEVELOPER_TOOLS):
            tools.append(name)
            assert scripts.get(name) == f'delfly_avoid.tools.{name}', name
            assert f"@cli.entry_point('{name}')" in body, name
    assert len(tools) >= 7 and set(tools) <= {row[0] for row in BAD}, tools
