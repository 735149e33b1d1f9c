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
Recorded lock-step flights: the event streams and summaries of seeded in-process flights.

test/data/lockstep_flights.json holds what the package flies (every shipped room, both
policies, a held-out seed, on the realistic renders), and the batch table of those
flights (``batch_table``: by room, each policy and both together); test_policy_registry.py
flies the same flights, makes the same table and compares. ``python test/flight_records.py``
rewrites the file (only when a change of behaviour is meant).
"""

import json
import os

from cue_streams import digest

FLIGHTS = [(room, controller) for room in ('office', 'plain', 'bookshelf')
           for controller in ('paper', 'adaptive')]
SEED, DURATION = 9, 12.0
PATH = os.path.join(os.path.dirname(__file__), 'data', 'lockstep_flights.json')


def record(room, controller):
    """Fly one recorded flight; return its summary, turn events and command digest."""
    from delfly_avoid.sim.lockstep import fly, FlightConfig
    f = fly(FlightConfig(room=room, seed=SEED, duration=DURATION,
                         control={'controller': controller}))
    summary = f.summary()
    summary.pop('cues', None)            # the cue selection's name is not behaviour
    return {'summary': summary, 'turns': f.turns, 'collisions': f.collisions,
            'commands': digest([round(float(c), 9) for c in f.rows['command']])}


def batch_table(records):
    """Return the batch's table lines of the recorded flights: each policy, and both."""
    from delfly_avoid.tools import batch
    flights = []
    for room, controller in FLIGHTS:
        summary = records[f'{room}/{controller}']['summary']
        flights += [{**summary, 'room': room, 'label': controller},
                    {**summary, 'room': room, 'label': 'both policies'}]
    rooms = list(dict.fromkeys(room for room, _ in FLIGHTS))
    return batch.table(flights, rooms, ['paper', 'adaptive', 'both policies'])[0]


if __name__ == '__main__':
    out = {f'{room}/{controller}': record(room, controller) for room, controller in FLIGHTS}
    out['batch_table'] = batch_table(out)
    with open(PATH, 'w') as fh:
        json.dump(out, fh, indent=1, sort_keys=True)
        fh.write('\n')
