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

"""The ament linter tests of `ros2 pkg create` (flake8, pep257, xmllint, copyright)."""

import ast
import os
import re
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    main_with_errors = pytest.importorskip('ament_flake8.main').main_with_errors
    rc, errors = main_with_errors(argv=[os.path.join(ROOT, 'delfly_avoid'),
                                        os.path.join(ROOT, 'test'),
                                        os.path.join(ROOT, 'launch'),
                                        os.path.join(ROOT, 'setup.py')])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    main = pytest.importorskip('ament_pep257.main').main
    rc = main(argv=[os.path.join(ROOT, 'delfly_avoid'), os.path.join(ROOT, 'test'),
                    os.path.join(ROOT, 'launch')])
    assert rc == 0, 'Found code style errors / warnings'


@pytest.mark.linter
@pytest.mark.xmllint
def test_xmllint():
    main = pytest.importorskip('ament_xmllint.main').main
    if shutil.which('xmllint') is None:
        pytest.skip('the xmllint program (libxml2-utils) is not installed')
    rc = main(argv=[os.path.join(ROOT, 'package.xml')])
    if rc != 0:
        # ament_xmllint fetches the format-3 schema from download.ros.org; without a
        # network only well-formedness can be checked (the manifest test below checks
        # the content the way colcon reads it)
        probe = subprocess.run(['xmllint', '--noout', os.path.join(ROOT, 'package.xml')],
                               capture_output=True, text=True)
        assert probe.returncode == 0, probe.stderr
        pytest.skip('package_format3.xsd cannot be fetched here: checked well-formedness only')


def test_package_xml_is_a_format3_ament_python_manifest():
    """Parse the manifest as colcon does (catkin_pkg); an invalid one is rejected."""
    package = pytest.importorskip('catkin_pkg.package')
    pkg = package.parse_package(os.path.join(ROOT, 'package.xml'))
    pkg.validate()
    assert pkg.package_format == 3 and pkg.name == 'delfly_avoid'
    assert pkg.get_build_type() == 'ament_python'
    deps = {d.name for d in pkg.exec_depends}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'diagnostic_msgs', 'rcl_interfaces',
            'python3-numpy', 'python3-opencv'} <= deps


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    main = pytest.importorskip('ament_copyright.main').main   # not on PyPI: Jazzy installs
    rc = main(argv=[os.path.join(ROOT, d) for d in CHECKED] + [os.path.join(ROOT, 'setup.py')])
    assert rc == 0, 'Found errors'


# What ament_copyright (0.17) wants of a source file, done its way where it is not
# installed: past a shebang or coding line and blank lines, a '#' comment block holds a
# "Copyright YEAR[-YEAR][, YEAR] NAME" line followed by every part of its Apache 2.0
# header template, in order, whitespace ignored (parser.identify_license).
CHECKED = ('delfly_avoid', 'test', 'launch')
APACHE2_HEADER = """{copyright}

Licensed under the Apache License, Version 2.0 (the "License");
you may not use this file except in compliance with the License.
You may obtain a copy of the License at

    http://www.apache.org/licenses/LICENSE-2.0

Unless required by applicable law or agreed to in writing, software
distributed under the License is distributed on an "AS IS" BASIS,
WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
See the License for the specific language governing permissions and
limitations under the License.
"""
_YEARS = r'(?:\d{4}-\d{4}|\d{4})'
COPYRIGHT_LINE = re.compile(r'^[^\n\r]?\s*(?:\\copyright\s*)?copyright(?:\s+\(c\))?\s+'
                            rf'({_YEARS}(?:,\s*{_YEARS})*),?\s+([^\n\r]+)$',
                            re.DOTALL | re.MULTILINE | re.IGNORECASE)


def header_problem(content):
    """Return why ament_copyright would refuse this file's header, or '' when it passes."""
    lines = content.splitlines()
    k = 0
    while k < len(lines) and lines[k].startswith('#') and (
            lines[k].startswith('#!') or 'coding=' in lines[k] or 'coding:' in lines[k]):
        k += 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    block = []
    while k < len(lines) and lines[k].startswith('#'):
        block.append(lines[k][2:])
        k += 1
    found = COPYRIGHT_LINE.search('\n'.join(block))
    if not found:
        return 'could not find copyright notice'
    remaining = ' '.join(('{copyright}' + '\n'.join(block)[found.end(2):]).split())
    last = -1
    for section in (' '.join(APACHE2_HEADER.split())).split('{copyright}'):
        if not section.strip():
            continue
        where = remaining.find(section.strip())
        if where <= last:
            return 'license=<unknown>'
        last = where
    return ''


def test_every_source_file_has_the_header_ament_copyright_accepts():
    """Stands in for ament_copyright where it cannot be installed."""
    paths = [os.path.join(ROOT, 'setup.py')]
    for folder in CHECKED:
        for dirpath, _dirs, files in os.walk(os.path.join(ROOT, folder)):
            paths += [os.path.join(dirpath, f) for f in files if f.endswith('.py')]
    refused = {p: header_problem(open(p, encoding='utf-8').read()) for p in paths}
    refused = {p: why for p, why in refused.items() if why}
    assert len(paths) > 90 and not refused, refused


def test_the_header_check_refuses_what_ament_copyright_refuses():
    good = open(os.path.join(ROOT, 'setup.py'), encoding='utf-8').read()
    assert header_problem(good) == ''
    assert header_problem('#!/usr/bin/env python3\n' + good) == ''
    spdx = '# Copyright 2026 delfly_avoid developers\n# SPDX-License-Identifier: Apache-2.0\n'
    assert header_problem(spdx + '"""Doc."""\n') == 'license=<unknown>'
    assert header_problem('"""Doc."""\n' + good) == 'could not find copyright notice'
    cut = good.replace('# limitations under the License.\n', '')
    assert header_problem(cut) == 'license=<unknown>'
    shuffled = good.replace('# Licensed under', '# Licensed  under')     # whitespace only
    assert header_problem(shuffled) == ''


def code_lines(fn):
    """Return a function's length in lines, its docstring left out."""
    body = fn.body
    doc = body[0] if body and isinstance(body[0], ast.Expr) and isinstance(
        getattr(body[0], 'value', None), ast.Constant) and isinstance(
        body[0].value.value, str) else None
    return fn.end_lineno - fn.lineno + 1 - ((doc.end_lineno - doc.lineno + 1) if doc else 0)


def package_files():
    """Yield the path of every module of the package."""
    for folder, _dirs, files in os.walk(os.path.join(ROOT, 'delfly_avoid')):
        yield from (os.path.join(folder, n) for n in sorted(files) if n.endswith('.py'))


def test_no_function_in_the_package_is_longer_than_60_lines():
    """A function that does one job fits on a screen (its numpydoc docstring aside)."""
    long = []
    for path in package_files():
        tree = ast.parse(open(path, encoding='utf-8').read())
        long += [(os.path.relpath(path, ROOT), n.name, code_lines(n))
                 for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and
                 code_lines(n) > 60]
    assert not long, long


def test_no_module_in_the_package_is_longer_than_500_lines():
    """A module of one role fits in a sitting: split one that grows past 500 lines."""
    long = []
    for path in package_files():
        with open(path, encoding='utf-8') as f:
            n = sum(1 for _ in f)
        if n > 500:
            long.append((os.path.relpath(path, ROOT), n))
    assert not long, long


CORES = ('vision', 'control', 'link', 'cues')


def undocumented(modules):
    """
    Return the public functions and methods with arguments but no numpydoc Parameters.

    A method that a base class documents (a protocol's: SideRule, Detection, Policy) is
    documented there; properties and functions of no argument need no section.
    """
    import importlib
    import inspect
    out = []
    for name in modules:
        module = importlib.import_module(name)
        for obj_name, obj in vars(module).items():
            if obj_name.startswith('_') or getattr(obj, '__module__', None) != name:
                continue
            items = [(obj_name, obj, None)] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                items += [(f'{obj_name}.{m}', f, obj) for m, f in vars(obj).items()
                          if not m.startswith('_') and
                          isinstance(f, (staticmethod, classmethod)) or inspect.isfunction(f)]
            for qual, fn, cls in items:
                fn = getattr(fn, '__func__', fn)
                if qual.rsplit('.', 1)[-1].startswith('_'):
                    continue
                args = [a for a in inspect.signature(fn).parameters if a not in ('self', 'cls')]
                if not args or 'Parameters\n' in (inspect.getdoc(fn) or ''):
                    continue
                method = qual.rsplit('.', 1)[-1]
                if cls is not None and any('Parameters\n' in (inspect.getdoc(
                        getattr(base, method, None)) or '') for base in cls.__mro__[1:]):
                    continue
                out.append(f'{name}.{qual}')
    return out


def core_modules():
    """Return the names of every module of the cores (and cues.py)."""
    names = ['delfly_avoid.cues']
    for part in CORES[:-1]:
        folder = os.path.join(ROOT, 'delfly_avoid', part)
        names += [f'delfly_avoid.{part}.{n[:-3]}' for n in sorted(os.listdir(folder))
                  if n.endswith('.py') and n != '__init__.py']
    return names


def test_every_public_function_of_the_cores_has_numpydoc_parameters():
    assert len(core_modules()) > 25
    missing = undocumented(core_modules())
    assert not missing, missing


def test_the_numpydoc_check_finds_a_function_without_its_section(tmp_path, monkeypatch):
    (tmp_path / 'toy_numpydoc.py').write_text(
        'def documented(x):\n    """Do.\n\n    Parameters\n    ----------\n    x : int\n'
        '        A number.\n\n    """\n\n\ndef bare(x):\n    """Do."""\n\n\n'
        'def no_args():\n    """Do."""\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert undocumented(['toy_numpydoc']) == ['toy_numpydoc.bare']
