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
Write generated rooms as room files (``sim.generator``).

    ros2 run delfly_avoid generate_rooms [--family corridor] --seeds 0-49 --out rooms/

One file per seed, ``OUT/FAMILY_SEED.json``, each a valid room file that ``--rooms``,
``delfly_sim``'s ``room`` parameter and ``demo --room`` take. Without ``--family`` a
seed's family is the short form's, ``SHORT_FORM[seed % 5]`` (any five seeds in a row hold
each of the five; every other family is named with ``--family``).
The same rooms need no files: ``--rooms generated:0-49`` (or
``generated:corridor:0-49``) flies them directly. Seeds 0-9999 are the training range,
10000-19999 validation, 20000-29999 the test range that no choice is made on.
"""

import json
import os
import sys

from . import cli
from ..sim import generator
from ..sim.world import check_room


def parser():
    """Return the argument parser."""
    ap = cli.ArgumentParser('generate_rooms', description=__doc__)
    ap.add_argument('--family', choices=generator.families(), default=None,
                    help='one family for every seed (default: each seed its own)')
    ap.add_argument('--seeds', type=cli.seeds, required=True,
                    help='a range such as 0-49 or a list such as 3,7')
    ap.add_argument('--out', required=True, help='the folder to write the room files to')
    return ap


@cli.entry_point('generate_rooms')
def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    families = {}
    for seed in args.seeds:
        doc = generator.generate(seed, args.family)
        check_room(doc)
        path = os.path.join(args.out, f'{doc["name"]}.json')
        with open(path + '.part', 'w', encoding='utf-8') as f:
            json.dump(doc, f, indent=1)
        os.replace(path + '.part', path)           # a file is whole or not there
        families[doc['generated']['family']] = families.get(doc['generated']['family'], 0) + 1
    print(f'{len(args.seeds)} rooms in {args.out}/: ' +
          ', '.join(f'{n} {f}' for f, n in families.items()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
