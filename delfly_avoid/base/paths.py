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

"""Where the package's config/ files are: the install share directory, else the source tree."""

import os

# this file is delfly_avoid/base/paths.py: config/ is two folders above its own
SOURCE_CONFIG = os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), 'config')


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
