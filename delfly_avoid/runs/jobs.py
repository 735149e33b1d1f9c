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
Flight jobs, and flying many of them on processes or on Dask.

* :class:`FlightJob` is the one record of a flight to fly: room, seed, duration, the
  rudder_controller parameters, the cues, the degradation; what a tool calls it (its
  room's name, its row's label, its output folder); who pilots it (the package's
  camera and controller, an oracle fed the truth: ``sim/oracle.py``, or a probe's);
* :func:`fly_job` flies one in-process (``sim/lockstep.py``) and returns its summary and
  its measures (metres flown, circling share: ``Flight.measures``): the unit of work a
  process-pool worker or a Dask worker runs;
* :func:`fly_many` flies a list of items with a function of one item, on a process pool
  here (``workers`` processes, Ctrl-C stops them at once and keeps what finished:
  :mod:`.pool`) or on a ``distributed.Client`` when one is given (a ``LocalCluster`` on
  127.0.0.1, or a real cluster's scheduler), and hands each result to ``record`` as it
  finishes; :func:`fly_ordered` returns the results in the items' order.

Dask is imported only when a client is given.
"""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
import functools

from .pool import fly_on_pool, install_worker
from ..sim.lockstep import FlightConfig


@dataclass(frozen=True)
class FlightJob:
    """One flight: where (a room name or file), which seed, how, flown by what."""

    room: str
    seed: int
    duration: float = FlightConfig.duration            # s
    control: dict = field(default_factory=dict)        # rudder_controller parameters
    degradation: float = FlightConfig.degradation
    cues: str = FlightConfig.cues                      # control.config.CUES
    lens: str = FlightConfig.lens                      # lens.LENSES
    name: str = ''               # the room's name in a tool's tables ('' = the room)
    label: str = ''              # the row it belongs to (batch: controller and cues)
    folder: str = ''             # where a flight through the nodes writes its output
    events: bool = False         # the summary carries the turns, at sim time from 0
    pilot: object = None         # a picklable callable of the FlightConfig giving its
    #                              pilot (sim.lockstep.Pilot); None: the camera's

    @property
    def config(self):
        """Return the in-process flight's FlightConfig."""
        return FlightConfig(room=self.room, seed=self.seed, duration=self.duration,
                            degradation=self.degradation, control=dict(self.control),
                            cues=self.cues, lens=self.lens, pilot=self.pilot)


def fly_job(job):
    """Fly one job in-process (lock-step); return its summary, the seed included."""
    from ..sim.lockstep import fly
    f = fly(job.config)
    summary = {**f.summary(), **f.measures(), 'seed': job.seed}
    if job.events:
        summary['events'] = [{**e, 't': e['stamp']} for e in f.turns]
    return summary


def _indexed(one, pair):
    k, item = pair
    return k, one(item)


def fly_many(one, items, record, client=None, workers=2, initializer=None, initargs=(),
             desc='flights'):
    """
    Fly ``one(item)`` for every item; call ``record(k, result)`` as each one finishes.

    Parameters
    ----------
    one : callable
        A picklable (module-level) function of one item.
    items : list
        What to fly; ``k`` in ``record`` is an item's index in it.
    record : callable
        Called in this process with (index, result) for every finished flight.
    client : distributed.Client, optional
        Fly on its workers (results in the order they finish); else on a process pool.
    workers : int
        The process pool's size.
    initializer, initargs
        The pool workers' initializer (default: :func:`.pool.install_worker`).
    desc : str
        The progress bar's label (the process pool's).

    Returns
    -------
    bool
        True when Ctrl-C stopped it (the flights that finished were recorded).

    """
    items = list(items)
    if client is not None:
        return _fly_on_client(client, one, items, record)
    pool = ProcessPoolExecutor(workers, initializer=initializer or install_worker,
                               initargs=initargs)
    return fly_on_pool(pool, functools.partial(_indexed, one), list(enumerate(items)),
                       lambda _pair, result: record(*result), desc)


def fly_ordered(one, items, client=None, workers=2, progress=None, desc='flights'):
    """
    Fly ``one(item)`` for every item; return the results in the items' order.

    ``progress`` (a tqdm bar, say) gets ``update(1)`` as each one finishes. Ctrl-C stops
    the flights and raises KeyboardInterrupt.
    """
    items = list(items)
    done = [None] * len(items)

    def record(k, result):
        done[k] = result
        if progress is not None:
            progress.update(1)
    if fly_many(one, items, record, client=client, workers=workers, desc=desc):
        raise KeyboardInterrupt
    return done


def _fly_on_client(client, one, items, record):
    from distributed import as_completed
    futures = client.map(one, items, pure=False)
    index = {f.key: k for k, f in enumerate(futures)}
    try:
        for future in as_completed(futures):
            record(index[future.key], future.result())
    except KeyboardInterrupt:
        client.cancel(futures)
        return True
    return False
