# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Where the package's config/ files are: the install share directory, else the source tree."""

import os

SOURCE_CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                             'config')


def config_path(*parts):
    """Return share/delfly_avoid/config/<parts> if installed there, else config/<parts>."""
    try:
        from ament_index_python.packages import get_package_share_directory
        p = os.path.join(get_package_share_directory('delfly_avoid'), 'config', *parts)
        if os.path.exists(p):
            return p
    except Exception:  # noqa: B902 - not installed, or no ament index: the source tree
        pass
    return os.path.join(SOURCE_CONFIG, *parts)
