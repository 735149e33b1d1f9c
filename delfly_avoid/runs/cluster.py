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
Dask for many flights: an existing cluster's scheduler, or a LocalCluster on 127.0.0.1.

:func:`scheduler_client` opens a ``distributed.Client`` of a scheduler's address (the
tools' ``--scheduler``), or gives None to fly on local processes as without Dask;
:func:`local_client` starts a ``LocalCluster`` on this machine's loopback (the tuner's
default). Dask is an optional extra (``python3 -m pip install "dask[distributed]"``),
imported only here and only when a client is asked for. No rclpy.
"""

import contextlib
import signal
import threading

PIP = 'python3 -m pip install "optuna>=4" "dask[distributed]>=2024.1"'


def _distributed():
    try:
        import distributed
    except ImportError as e:
        raise SystemExit(f'--scheduler needs Dask distributed ({e}).\n'
                         f'Install it with:  {PIP}') from None
    return distributed


@contextlib.contextmanager
def scheduler_client(address):
    """
    Yield a Client of the scheduler at ``address``, or None when it is ''.

    Parameters
    ----------
    address : str
        A Dask scheduler's address (``tcp://HOST:8786``), or '' for local processes.

    Yields
    ------
    distributed.Client or None
        The client (closed on leaving), or None.

    """
    if not address:
        yield None
        return
    client = _distributed().Client(address, timeout='30s')
    try:
        yield client
    finally:
        client.close()


def local_client(workers):
    """
    Return a Client of a LocalCluster of ``workers`` processes on 127.0.0.1.

    Parameters
    ----------
    workers : int
        Its worker processes (one thread each).

    Returns
    -------
    distributed.Client
        The client.

    """
    import dask
    Client, LocalCluster = _distributed().Client, _distributed().LocalCluster
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ in its workers, which turns off glibc's
    # dynamic mmap threshold: every frame's large numpy temporaries are then mapped and
    # unmapped anew, and a flight takes twice as long (6.4 s against 3.3 s here)
    dask.config.set({'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': None})
    # the workers are started with SIGINT ignored (they inherit it): a terminal's Ctrl-C
    # reaches the whole process group, and only this process should stop (keeping the
    # finished work) and then close the cluster, without a traceback from every worker
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host='127.0.0.1', dashboard_address='127.0.0.1:0',
                               worker_dashboard_address='127.0.0.1:0')
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster)
