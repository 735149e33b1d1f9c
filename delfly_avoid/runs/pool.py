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
Flights on a process pool that Ctrl-C stops at once, keeping every flight that finished.

:func:`fly_on_pool` flies ``one(item)`` for every item on a ``ProcessPoolExecutor``
whose workers run :func:`install_worker`, and hands each result to ``record``
as it arrives. On Ctrl-C (KeyboardInterrupt in the main process) it cancels the queued
flights, sends SIGINT to every worker (the running flight ends; a node-engine flight
stops its node processes first), records what finished meanwhile, and terminates a
worker that is still running after the grace time. Used by ``batch`` and ``ablation``.
"""

from concurrent.futures import as_completed
import contextlib
import faulthandler
import os
import signal
import time

from tqdm import tqdm

from ..base.interrupts import FirstSignal


class WorkerInterrupt(FirstSignal):
    """
    SIGINT in a worker process: stop the flight it is flying, once; never an idle worker.

    A terminal's Ctrl-C reaches the tool, its workers and their node processes at once,
    and the tool sends SIGINT to its workers again: the first one ends the running
    flight (KeyboardInterrupt, so the flight stops its node processes), any later one is
    ignored, and a worker that waits for work stays until the pool shuts down. One per
    worker process (:data:`WORKER`); it raises only while a flight runs.
    """

    def __init__(self):
        super().__init__((signal.SIGINT,), raising=False)

    @property
    def interrupted(self):
        """Return whether the worker got its Ctrl-C."""
        return self.stopping

    def install(self):
        """Make this the worker's SIGINT handler; SIGUSR1 prints its Python stacks."""
        super().install()
        # SIGUSR1: the worker's Python stacks to stderr (sent before a stuck one is killed)
        with contextlib.suppress(OSError, ValueError, AttributeError):   # no stderr fd
            faulthandler.register(signal.SIGUSR1, all_threads=True)

    def call(self, one, item):
        """Return ``one(item)``, unless the tool was interrupted before it began."""
        if self.stopping:
            raise KeyboardInterrupt
        self.raising = True               # a signal now ends the running flight
        try:
            return one(item)
        finally:
            self.raising = False


WORKER = WorkerInterrupt()


def install_worker():
    """Install this worker process's :data:`WORKER` (a pool's ``initializer``)."""
    WORKER.install()


def _call(one, item):
    return WORKER.call(one, item)


def fly_on_pool(executor, one, items, record, desc, grace=60.0):
    """
    Fly ``one(item)`` for every item; ``record(item, result)`` each as it finishes.

    Parameters
    ----------
    executor : concurrent.futures.ProcessPoolExecutor
        Its workers installed :func:`install_worker`; shut down on return.
    one : callable
        A picklable function of one item.
    items : list
        What to fly.
    record : callable
        Called in this process with (item, result) for every finished flight.
    desc : str
        The progress bar's label.
    grace : float
        Seconds the running flights get to stop after Ctrl-C, s.

    Returns
    -------
    bool
        True when Ctrl-C stopped it.

    """
    futures, done = {}, set()
    try:
        futures = {executor.submit(_call, one, item): item for item in items}
        for future in tqdm(as_completed(futures), total=len(items), unit='flight',
                           desc=desc):
            done.add(future)        # a flight stopped by Ctrl-C raises KeyboardInterrupt
            record(futures[future], future.result())
    except KeyboardInterrupt:
        _stop(executor, futures, done, record, grace)
        return True
    executor.shutdown()
    return False


def _finished(future):
    return future.done() and not future.cancelled() and future.exception() is None


def _stop(executor, futures, done, record, grace):
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)   # stopping: ignore more
    print('\ninterrupted: cancelling the queued flights and stopping the running ones',
          flush=True)
    workers = list((getattr(executor, '_processes', None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for p in workers:
        with contextlib.suppress(OSError):
            os.kill(p.pid, signal.SIGINT)
    # polled, not concurrent.futures.wait(): the pool cancels the queued futures from its
    # own thread a moment later, and a cancel() wakes no waiter (the wait ran out its
    # whole timeout although nothing was left to run)
    end = time.monotonic() + grace
    while not all(f.done() for f in futures) and time.monotonic() < end:
        time.sleep(0.05)
    for future in futures:
        if future not in done and _finished(future):
            done.add(future)
            record(futures[future], future.result())   # finished before the stop
    for p in workers:
        if p.is_alive():
            with contextlib.suppress(OSError):
                os.kill(p.pid, signal.SIGUSR1)
            p.join(1.0)
            p.terminate()
        p.join(5.0)
    signal.signal(signal.SIGINT, previous)
    written = sum(1 for future in done if _finished(future))
    print(f'interrupted: {written} of {len(futures)} flights finished and are written',
          flush=True)
