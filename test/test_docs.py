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
The README and docs/ say what the code is.

* The README is a few screens (at most 15,000 characters), in the order a ROS user reads.
* Every command shown exists: make targets, executables, modules, launch files and their
  arguments, and the options given to our own tools.
* Every linked file, anchor and figure exists.
* The topic and parameter tables in docs/nodes.md are the code's (tools/doc_tables.py).
* The docs read as facts, not as a log: no commit hashes, no before / now columns.
"""

import glob
import importlib.util
import os
import re
import shlex

from delfly_avoid import system
from delfly_avoid.base import params as P
from delfly_avoid.sim import system as sim_system
from delfly_avoid.tools.doc_tables import tables
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = os.path.join(ROOT, 'README.md')
DOCS = sorted(glob.glob(os.path.join(ROOT, 'docs', '*.md')))
PAGES = [README] + DOCS


def text(path):
    return open(path, encoding='utf-8').read()


def test_the_readme_is_a_few_screens_in_the_order_a_user_reads():
    body = text(README)
    assert len(body) <= 15000, len(body)
    order = ['## The two commands', '## On a real ROS 2 Jazzy ground station', '## Data flow',
             '## Nodes', '## The result', '## Documentation']
    where = [body.find(h) for h in order]
    assert all(w > 0 for w in where) and where == sorted(where), dict(zip(order, where))
    for must in ('make demo', 'make test', 'rosdep init', 'rosdep update',
                 'PIP_BREAK_SYSTEM_PACKAGES=1 rosdep install', 'colcon build',
                 'source /opt/ros/jazzy/setup.bash', 'ros2 launch', 'ros2 param set',
                 'camera:=', 'de Croon'):
        assert must in body, must
    assert '<this repository>' not in body
    ci = text(os.path.join(ROOT, '.ci', 'run'))
    assert 'make test' in ci


def slug(heading):
    """Return GitHub's anchor of a Markdown heading."""
    h = heading.strip().lower().replace('`', '')
    h = re.sub(r'[^\w\- ]', '', h)
    return h.replace(' ', '-')


def anchors(path):
    return {slug(m) for m in re.findall(r'^#+ (.+)$', text(path), re.M)}


LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')


@pytest.mark.parametrize('page', PAGES, ids=os.path.basename)
def test_every_link_figure_and_anchor_exists(page):
    for target in LINK.findall(text(page)):
        if re.match(r'[a-z]+://', target):
            continue
        path, _, anchor = target.partition('#')
        full = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
        assert os.path.exists(full), f'{os.path.basename(page)} links {target}: no such file'
        if anchor:
            assert anchor in anchors(full), f'{os.path.basename(page)} links {target}'


def test_the_nodes_tables_are_the_codes():
    body = text(os.path.join(ROOT, 'docs', 'nodes.md'))
    for node in P.NODES:
        assert tables(node) in body, f'the tables of {node} are stale in docs/nodes.md: ' \
            'run `python -m delfly_avoid.tools.doc_tables --write docs/nodes.md`'


def test_the_docs_read_as_facts_not_as_a_log():
    for page in PAGES:
        body = text(page)
        hashes = [h for h in re.findall(r'\b[0-9a-f]{7,40}\b', body)
                  if re.search(r'[a-f]', h) and re.search(r'\d', h)]
        assert not hashes, (os.path.basename(page), hashes)
        headers = [line for line in body.splitlines() if line.startswith('| ') and
                   re.search(r'\|\s*(before|now)\b', line, re.I)]
        assert not headers, (os.path.basename(page), headers)


# --------------------------------------------------------------------- commands shown
def shown_commands():
    """Every command line in a code block or an inline code span, with its page."""
    out = []
    for page in PAGES:
        body = text(page)
        for block in re.findall(r'```[a-z]*\n(.*?)```', body, re.S):
            joined = block.replace('\\\n', ' ')
            for line in joined.splitlines():
                line = line.split('  #')[0].strip()
                if line and not line.startswith(('#', '{', '"', '/**')):
                    out.append((page, line))
        for span in re.findall(r'`([^`\n]+)`', re.sub(r'```.*?```', '', body, flags=re.S)):
            if span.startswith(('make ', 'python -m ', 'ros2 ', 'evaluate_cues ',
                                'tune_controller ', 'learn_textons ')):
                out.append((page, span))
    return out


def makefile_targets():
    return set(re.findall(r'^([a-z][\w-]*):', text(os.path.join(ROOT, 'Makefile')), re.M))


def console_scripts():
    return set(re.findall(r"'(\w+) = delfly_avoid\.", text(os.path.join(ROOT, 'setup.py'))))


PARSERS = {
    'delfly_avoid.tools.demo': 'parser', 'delfly_avoid.tools.batch': 'parser',
    'delfly_avoid.tools.tune_controller': 'parser',
    'delfly_avoid.tools.evaluate_cues': 'parser',
    'delfly_avoid.tools.generate_rooms': 'parser',
    'delfly_avoid.tools.train_detector': 'parser',
}
SCRIPT_MODULES = {'evaluate_cues': 'delfly_avoid.tools.evaluate_cues',
                  'tune_controller': 'delfly_avoid.tools.tune_controller'}


def options_of(module):
    import importlib
    ap = getattr(importlib.import_module(module), PARSERS[module])()
    return {o for a in ap._actions for o in a.option_strings}


def check_options(module, words, where):
    known = options_of(module)
    for w in words:
        if w.startswith('--'):
            assert w.split('=')[0] in known, f'{where}: {module} has no option {w}'


def check(page, line):
    where = f'{os.path.basename(page)}: {line}'
    for part in re.split(r'\s*(?:&&|;|\|)\s*', line):
        try:
            words = shlex.split(part)
        except ValueError:
            words = part.split()
        while words and '=' in words[0] and not words[0].startswith('-'):
            words = words[1:]                               # VAR=value prefixes
        if not words:
            continue
        cmd = words[0]
        if cmd == 'make':
            for target in [w for w in words[1:] if '=' not in w]:
                assert target in makefile_targets(), f'{where}: no make target {target}'
        elif cmd in ('python', 'python3') and words[1:2] == ['-m']:
            module = words[2]
            if module.startswith('delfly_avoid'):
                assert importlib.util.find_spec(module), f'{where}: no module {module}'
                if module in PARSERS:
                    check_options(module, words[3:], where)
        elif cmd == 'ros2' and words[1:3] == ['run', system.PACKAGE]:
            assert words[3] in console_scripts(), f'{where}: no executable {words[3]}'
            module = f'delfly_avoid.tools.{words[3]}'
            if module in PARSERS:
                check_options(module, words[4:], where)
        elif cmd == 'ros2' and words[1:3] == ['launch', system.PACKAGE]:
            launch = words[3]
            assert os.path.exists(os.path.join(ROOT, 'launch', launch)), where
            declared = (system.GROUND_STATION_ARGUMENTS if launch.startswith('ground')
                        else sim_system.SIM_ARGUMENTS)
            for w in words[4:]:
                if ':=' in w:
                    assert w.split(':=')[0] in declared, f'{where}: no launch argument {w}'
        elif cmd in SCRIPT_MODULES:
            assert cmd in console_scripts(), where
            check_options(SCRIPT_MODULES[cmd], words[1:], where)
        elif cmd.startswith('install/delfly_avoid/lib/delfly_avoid/'):
            assert os.path.basename(cmd) in console_scripts(), where


def test_every_command_shown_exists():
    lines = shown_commands()
    assert len(lines) > 40
    for page, line in lines:
        check(page, line)


def test_the_checker_catches_what_does_not_exist():
    for bad in ('make flyaway', 'python -m delfly_avoid.tools.nothing',
                'python -m delfly_avoid.tools.batch --no-such-option',
                'ros2 run delfly_avoid teleport',
                'ros2 run delfly_avoid batch --no-such-option',
                'ros2 launch delfly_avoid ground_station.launch.py warp:=9',
                'tune_controller --trails 3'):
        with pytest.raises(AssertionError):
            check(README, bad)


def test_no_code_cites_the_dated_studies_page():
    """The studies log is a page for readers: the code and the tests cite what holds now."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    files = [p for folder in ('delfly_avoid', 'launch', 'test', 'config')
             for p in glob.glob(os.path.join(root, folder, '**', '*.*'), recursive=True)
             if p.endswith(('.py', '.yaml', '.json')) and os.path.abspath(p) != __file__]
    assert len(files) > 100
    citing = [os.path.relpath(p, root) for p in files
              if 'studies-' in open(p, encoding='utf-8', errors='replace').read()]
    assert not citing, citing


def test_the_names_are_the_glossarys():
    """No parameter, topic or cue is named by a synonym the glossary turns away."""
    from delfly_avoid import cues, topics
    glossary = text(os.path.join(ROOT, 'docs', 'design.md'))
    assert '## One name for one thing' in glossary
    names = [p.name for node in P.NODES.values() for p in node]
    names += list(cues.TABLE) + [v for k, v in vars(topics).items()
                                 if k.isupper() and isinstance(v, str)]
    bad = [n for n in names if re.search(r'tmg|texture|turn_direction|fig6|fig_6', n.lower())]
    assert not bad, bad
    # an old name lives only as a row's ``old``, for one release
    olds = [p.old for node in P.NODES.values() for p in node if p.old]
    assert 'adaptive.turn_direction' in olds and not set(olds) & set(names)
