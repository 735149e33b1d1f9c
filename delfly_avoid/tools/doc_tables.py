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
Print docs/nodes.md's topic and parameter tables of every node (from the code).

    python -m delfly_avoid.tools.doc_tables [--write docs/nodes.md]

test/test_docs.py checks that docs/nodes.md holds exactly these tables; the topics come
from topics.NODE_TOPICS, the parameters from params.NODES.
"""

import json
import sys

from .. import topics as T
from ..base import params as P


def _value(v):
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return '[' + ', '.join(_value(x) for x in v) + ']'
    return repr(v)


def _num(x):
    return str(int(x)) if float(x).is_integer() else f'{x:g}'


def _cell(text):
    return str(text).replace('|', '\\|')


def tables(node):
    """Return the Markdown topic and parameter tables of one node."""
    lines = ['| direction | topic | type | meaning |', '|---|---|---|---|']
    for d, topic, kind, text in T.NODE_TOPICS[node]:
        lines.append(f'| {d} | `{topic}` | {kind} | {_cell(text)} |')
    lines += ['', '| parameter | default | range | meaning |', '|---|---|---|---|']
    for s in P.NODES[node]:
        if s.choices:
            rng = ', '.join(map(str, s.choices))
        elif s.lo is not None or s.hi is not None:
            rng = f'{_num(s.lo)} .. {_num(s.hi)}' + (f' {s.unit}' if s.unit else '')
        else:
            rng = s.unit
        lines.append(f'| `{s.name}` | `{_value(s.default)}` | {_cell(rng)} | '
                     f'{_cell(s.description)} |')
    return '\n'.join(lines)


def rewrite(text):
    """Return docs/nodes.md's text with every node's tables replaced by the code's."""
    for node in P.NODES:
        start = text.index('| direction | topic | type | meaning |', text.index(f'## `{node}`'))
        params = text.index('| parameter | default | range | meaning |', start)
        end = params
        for line in text[params:].split('\n'):
            if not line.startswith('|'):
                break
            end += len(line) + 1
        text = text[:start] + tables(node) + '\n' + text[end:]
    return text


def main(argv=None):
    """Print every node's tables; ``--write PATH`` puts them into docs/nodes.md instead."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ['--write'] and len(argv) == 2:
        with open(argv[1], encoding='utf-8') as f:
            text = f.read()
        with open(argv[1], 'w', encoding='utf-8') as f:
            f.write(rewrite(text))
        return 0
    for node in P.NODES:
        print(f'### `{node}`\n')
        print(tables(node))
        print()
    return 0


if __name__ == '__main__':
    sys.exit(main())
