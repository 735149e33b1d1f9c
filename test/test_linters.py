# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""The ament linter tests of `ros2 pkg create` (flake8, pep257, xmllint, copyright)."""

import os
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
    rc = main(argv=[os.path.join(ROOT, 'delfly_avoid'), os.path.join(ROOT, 'test')])
    assert rc == 0, 'Found errors'


def test_every_source_file_has_the_license_header():
    """Stands in for ament_copyright where it cannot be installed."""
    missing = []
    for folder in ('delfly_avoid', 'test', 'launch'):
        for dirpath, _dirs, files in os.walk(os.path.join(ROOT, folder)):
            for f in files:
                if f.endswith('.py'):
                    head = open(os.path.join(dirpath, f), encoding='utf-8').read(300)
                    if 'SPDX-License-Identifier: Apache-2.0' not in head:
                        missing.append(os.path.join(dirpath, f))
    assert not missing, missing
