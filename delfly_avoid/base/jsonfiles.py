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

"""The package's JSON data files: written atomically, read defensively. No rclpy."""

import json
import os

from .configs import quote


def write_atomic(path, doc):
    """Write ``doc`` as indented JSON to ``path`` atomically (temp file, then rename)."""
    write_text_atomic(path, json.dumps(doc, indent=1) + '\n')


def write_text_atomic(path, text):
    """Write ``text`` to ``path`` atomically: a temporary file, then a rename."""
    tmp = f'{path}.tmp{os.getpid()}'
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
    os.replace(tmp, path)


def read_capped(path, max_bytes, error, what):
    """
    Return the parsed JSON of a file of at most ``max_bytes``; else raise ``error``.

    The size is checked before the file is read, NaN and Infinity are refused, and deep
    nesting or a huge number is an ``error(reason)`` like a missing file; ``what`` names
    the kind of file in the reason ('dictionary', 'detector').
    """
    name = quote(str(path))

    def no_constant(constant):
        raise ValueError(f'{constant} is not a number a {what} file may hold')
    try:
        full = os.path.expanduser(path)
        size = os.path.getsize(full)
        if size > max_bytes:
            raise error(f'{name}: {size} bytes, more than the {max_bytes} a {what} file '
                        'may have')
        with open(full, encoding='utf-8') as f:
            return json.loads(f.read(max_bytes + 1), parse_constant=no_constant)
    except error:
        raise
    except (OSError, ValueError, RecursionError, MemoryError) as e:
        raise error(f'cannot read {what} {name}: {quote(str(e))}') from None
