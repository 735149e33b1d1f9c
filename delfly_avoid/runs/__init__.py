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
The flight library: one job record, flying many flights, Ctrl-C, the per-room rates.

Every command-line tool and probe flies its flights through here: :class:`FlightJob`
(one flight to fly), :func:`fly_job` (one, in-process), :func:`fly_many` and
:func:`fly_ordered` (many, on a process pool or a Dask client; Ctrl-C keeps what
finished: :mod:`.pool`), the oracles' flights (:mod:`.oracles`: an oracle is a job's
pilot, fed the truth), and the figures of a set of flights, :func:`rates` and
:func:`per_room` (``sim/metrics.py``).

May import ``sim`` and everything below it; only the tools import it. No rclpy.
"""

from .jobs import FlightJob, fly_job, fly_many, fly_ordered
from .oracles import fly_oracle, oracle_jobs
from .pool import fly_on_pool, install_worker, WORKER
from ..sim.metrics import per_room, rates

__all__ = ['FlightJob', 'fly_job', 'fly_many', 'fly_on_pool', 'fly_oracle', 'fly_ordered',
           'install_worker', 'oracle_jobs', 'per_room', 'rates', 'WORKER']
