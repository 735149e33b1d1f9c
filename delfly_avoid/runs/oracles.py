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
The oracles' flights, flown by :func:`~.jobs.fly_job` as every flight is.

Each oracle (:data:`delfly_avoid.sim.oracle.ORACLES`) is a flight job's pilot.

:func:`oracle_jobs` makes the jobs of a set of rooms and seeds, :func:`fly_oracle` flies
one and returns its summary as the oracle study records it (``tools/results.py``,
``tools/bench/oracle.py``): the oracle as its ``label``, controller ``oracle``, cues
``truth``, the room's family, floats to 4 places. No rclpy.
"""

from .jobs import FlightJob, fly_job
from ..sim import generator
from ..sim.oracle import OracleFlight, ORACLES


def oracle_jobs(rooms, seeds, duration=60.0, oracles=None):
    """Return a FlightJob per room (spec), seed and oracle ({label: Oracle}), room by room."""
    return [FlightJob(spec, seed, duration, pilot=OracleFlight(oracle), label=label)
            for spec in rooms for seed in seeds
            for label, oracle in (oracles or ORACLES).items()]


def fly_oracle(job):
    """Fly one oracle's job; return its summary and measures, as the oracle study keeps them."""
    f = fly_job(job)
    f.pop('turns_by_cue', None)
    generated = generator.of_spec(job.room)
    return {**{k: (round(v, 4) if isinstance(v, float) else v) for k, v in f.items()},
            'family': generated[1] if generated else f['room'], 'label': job.label,
            'controller': 'oracle', 'cues': 'truth'}
