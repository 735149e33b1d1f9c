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
The main job: a closed-loop DelFly flight in a simulated room, through ROS and MAVLink.

    ros2 run delfly_avoid demo [--room office] [--duration 60] [--seed 1]
        [--degradation 0.5] [--cues both|optic_flow|appearance|none] [--output DIR]
        [--lockstep] [--set controller=paper ...]

Starts delfly_sim, texton_entropy, optic_flow, rudder_controller and mavlink_bridge as
separate processes (the installed executables, what ``ros2 run`` starts), talking over
topics and over MAVLink on 127.0.0.1, plus bag_recorder. With ``--cues none`` no bridge
runs: the rudder stays with the simulated pilot, who flies straight. At the end it prints
a summary and writes into the output folder: ``bag/`` (rosbag2, MCAP, every topic, the
overlay and the markers too: Foxglove opens it), ``flight.png`` (like the paper's fig. 7),
``flight.mp4`` (the overlay beside a top view: flight_analysis --video), ``summary.json``
and ``logs/``; the bag's
analysis is :mod:`delfly_avoid.tools.flight_analysis`, which also runs on its own.
Every process gets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and this run's ROS_DOMAIN_ID.
With ``--lockstep`` the flight runs on sim time (sim.system.lockstep): delfly_sim publishes
/clock and waits for the pipeline's answer to every frame, so a seed gives one flight, as
fast as the pipeline answers; ``duration`` is then sim time.
"""

import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

from . import cli
from .cli import controller_settings
from .flight_analysis import analyse
from .. import system
from ..base import params as P
from ..control.config import CUES
from ..sim import system as sim_system
from ..sim.system import FIRST_FRAME, FLIGHT_OVER
from ..sim.world import load_room


def run_env():
    """Return the environment of every process of this run (loopback, own domain)."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if not env.get('ROS_DOMAIN_ID'):             # the user's own id when one is set
        env['ROS_DOMAIN_ID'] = str(random.Random(os.getpid()).randint(1, 101))
    env['MAVLINK20'] = '1'
    env['PYTHONUNBUFFERED'] = '1'
    return env


def executable(name):
    """Return install/delfly_avoid/lib/delfly_avoid/<name>."""
    from ament_index_python.packages import get_package_prefix
    return os.path.join(get_package_prefix('delfly_avoid'), 'lib', 'delfly_avoid', name)


def free_udp_port():
    """Return a free UDP port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _param_args(params):
    out = []
    for k, v in params.items():
        if isinstance(v, bool):
            text = 'true' if v else 'false'
        elif isinstance(v, list):
            text = json.dumps(v)               # YAML flow sequence
        else:
            text = str(v)
        out += ['-p', f'{k}:={text}']
    return out


def plan(opts, out_dir, port):
    """Return [(executable, parameters)] of the flight: sim.system.simulation() for opts."""
    arguments = {'output': os.path.join(out_dir, 'bag'), 'room': opts.room,
                 'seed': opts.seed, 'degradation': float(opts.degradation),
                 'lens': opts.lens,
                 'duration': float(opts.duration), **sim_system.udp_connections(port)}
    out = []
    for spec in sim_system.simulation():
        if system.runs(spec, opts.cues):
            params = system.resolve(spec, arguments, opts.cues)
            if spec.executable == 'rudder_controller':
                params.update(settings_of(opts))
            # a caller's own settings per executable (the benches: the overlay off)
            params.update((getattr(opts, 'node_params', None) or {}).get(spec.executable, {}))
            if getattr(opts, 'lockstep', False):
                params.update(sim_system.lockstep(spec.executable, arguments, opts.cues))
            elif spec.executable == 'delfly_sim':
                # the simulator ends the flight `duration` s after the pilot lets go
                params['stop_after'] = float(opts.duration) + params.get('start_delay', 0.0)
            out.append((spec.executable, params))
    return out


def start_nodes(opts, out_dir, env, skip=()):
    """Start every process of the flight but ``skip``; return [(name, Popen)] in order."""
    logs = os.path.join(out_dir, 'logs')
    os.makedirs(logs, exist_ok=True)
    procs = []
    try:
        for name, params in plan(opts, out_dir, free_udp_port()):
            if name in skip:
                continue
            log = open(os.path.join(logs, f'{name}.log'), 'w')
            cmd = [executable(name), '--ros-args', *_param_args(params)]
            procs.append((name, subprocess.Popen(cmd, env=env, stdout=log,
                                                 stderr=subprocess.STDOUT)))
            if name == 'bag_recorder':   # its subscriptions exist before the flight starts
                if wait_for_line(procs, out_dir, 'recording ', 60.0, name='bag_recorder'):
                    raise RuntimeError('bag_recorder died:\n' +
                                       _log(out_dir, 'bag_recorder'))
    except BaseException:                # Ctrl-C or a failure: stop what was started
        stop_nodes(procs)
        raise
    return procs


def stop_nodes(procs, timeout=15.0):
    """
    SIGINT every process (recorder last, so the bag holds the end); return exit codes.

    The recorder gets four times ``timeout`` to write and close its bag. One SIGINT: a
    node stops between two callbacks by itself (``nodes.common.spin``), and a second
    signal would end it at once. One that does not stop in time dumps its Python stacks
    into its log (SIGUSR1) and is killed (exit code -9).
    """
    codes = {}
    # a second Ctrl-C while the nodes stop would leave them running: ignore it meanwhile
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        _stop_each(procs, timeout, codes)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return codes


def _stop_each(procs, timeout, codes):
    for name, p in sorted(procs, key=lambda np_: np_[0] == 'bag_recorder'):
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout * (4 if name == 'bag_recorder' else 1))
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGUSR1)      # its Python stacks into its log
                time.sleep(1.0)
                p.kill()
                p.wait()
        codes[name] = p.returncode


def progress(out_dir, seconds, hold=2.0):
    """Return a progress line: seconds flown, turns and collisions so far (from the logs)."""
    def count(name, text):
        return _log(out_dir, name).count(text)
    return (f'  {max(0.0, seconds - hold):5.1f} s flown: '
            f'{count("rudder_controller", "turn started by")} turns, '
            f'{count("delfly_sim", ": collision ")} collisions')


def _log(out_dir, name):
    try:
        with open(os.path.join(out_dir, 'logs', f'{name}.log'), errors='replace') as f:
            return f.read()
    except OSError:
        return ''


def wait_for_line(procs, out_dir, text, timeout, name='delfly_sim'):
    """Wait until ``name``'s log holds ``text``; return a process that died, or None."""
    end = time.monotonic() + timeout
    while text not in _log(out_dir, name):
        died = next((n for n, p in procs if p.poll() is not None), None)
        if died:
            return died
        if time.monotonic() > end:
            raise RuntimeError(f'{name} did not log {text!r} in {timeout:.0f} s')
        time.sleep(0.05)
    return None


def wait_for_first_frame(procs, out_dir, timeout=120.0):
    """Wait until delfly_sim has published its first frame; return a died process or None."""
    return wait_for_line(procs, out_dir, FIRST_FRAME, timeout)


def _fly_real_time(procs, out_dir, duration, hold=2.0):
    """Let the real-time flight run until the simulator ends it (``duration`` s flown)."""
    start = time.monotonic()
    end = start + 60.0 + 3.0 * (duration + hold)     # a stalled simulator still ends
    shown = start
    while FLIGHT_OVER not in _log(out_dir, 'delfly_sim'):
        time.sleep(0.25)
        died = next((n for n, p in procs if p.poll() is not None), None)
        if died:
            return died
        if time.monotonic() > end:
            raise RuntimeError(f'delfly_sim did not end the flight in {end - start:.0f} s')
        if time.monotonic() - shown >= 5.0:
            shown = time.monotonic()
            print(progress(out_dir, shown - start, hold), flush=True)
    return None


def _fly_once(opts, out_dir, env):
    """Start the processes, fly, stop them; return (the process that died, codes, wall s)."""
    procs = start_nodes(opts, out_dir, env)
    died, wall = None, 0.0
    try:
        # the flight is counted from the simulator's first frame, not from the start of the
        # processes: on a loaded machine starting them can take seconds
        died = wait_for_first_frame(procs, out_dir)
        start = time.monotonic()
        if died:
            pass
        elif opts.lockstep:       # as fast as the pipeline answers; the sim says when
            died = wait_for_line(procs, out_dir, FLIGHT_OVER, 120.0 + 60.0 * opts.duration)
        else:
            died = _fly_real_time(procs, out_dir, opts.duration)
        wall = time.monotonic() - start
    finally:
        codes = stop_nodes(procs)
    return died, codes, wall


PORT_TAKEN = 'Address already in use'
PORT_ATTEMPTS = 3


def run(opts):
    """Fly once; return the summary dict."""
    out_dir = os.path.abspath(opts.output)
    os.makedirs(out_dir, exist_ok=True)
    bag = os.path.join(out_dir, 'bag')
    room = load_room(opts.room)
    env = run_env()
    mode = 'lock-step, sim time' if opts.lockstep else 'real time'
    print(f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, discovery on localhost; flying '
          f'{opts.duration:.0f} s in the {room.name} room ({flown_by(opts)}, {mode}) ...',
          flush=True)
    for attempt in range(1, PORT_ATTEMPTS + 1):
        if os.path.exists(bag):
            shutil.rmtree(bag)
        died, codes, wall = _fly_once(opts, out_dir, env)
        # the simulator's MAVLink port is picked free, and another process may take it
        # before the simulator binds it (a socket of a flight beside this one): fly again
        # on a new port, since nothing of this flight has flown yet
        if not (died and PORT_TAKEN in _log(out_dir, died)) or attempt == PORT_ATTEMPTS:
            break
        print(f'  {died}: its MAVLink port was taken before it bound it; starting again '
              'on another', flush=True)
    if died:
        log = open(os.path.join(out_dir, 'logs', f'{died}.log')).read()
        raise RuntimeError(f'{died} exited early ({codes[died]}):\n{log[-3000:]}')
    if not os.path.exists(os.path.join(bag, 'metadata.yaml')):
        raise RuntimeError(f'the bag was not closed (exit codes {codes}; `bag_recorder '
                           f'--recover {bag}` makes what reached the disk readable):\n' +
                           _log(out_dir, 'bag_recorder')[-3000:])
    params = dict(plan(opts, out_dir, 0))
    summary = analyse(bag, room, out_dir, opts.cues, opts.seed, opts.degradation,
                      controls=params.get('rudder_controller'),
                      start_delay=params['delfly_sim'].get('start_delay', 0.0),
                      video=None if opts.no_video else os.path.join(out_dir, 'flight.mp4'))
    summary['exit_codes'] = codes
    summary['mode'] = 'lockstep' if opts.lockstep else 'real time'
    summary['wall_time_s'] = round(wall, 2)
    if opts.lockstep:
        summary['real_time_factor'] = round(opts.duration / wall, 2)
        # frames that went on without the pipeline's answer: such a flight is not exact
        found = re.search(r'(\d+) frames without an answer', _log(out_dir, 'delfly_sim'))
        summary['frames_without_answer'] = int(found.group(1)) if found else None
        print(f'  lock-step          {opts.duration:.0f} s of sim time in {wall:.1f} s: '
              f'{opts.duration / wall:.2f}x real time')
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump({k: v for k, v in summary.items() if k != 'figure'}, f, indent=1)
    print(f'  output             {out_dir}: bag/, flight.png, '
          f'{"" if opts.no_video else "flight.mp4, "}summary.json, logs/')
    return summary


def flown_by(opts):
    """Return what steers the flight: the controller and its cues, or the pilot alone."""
    if CUES[opts.cues] is None:
        return 'no controller: the pilot flies straight'
    chosen = settings_of(opts).get('controller')
    controller = chosen or P.defaults('rudder_controller')['controller']
    cues = {'both': 'both cues'}.get(opts.cues, f'{opts.cues} cue only')
    return f'{controller} controller, {cues}'


def settings_of(opts):
    """Return the flight's rudder_controller settings: ``--set``'s, then ``opts.control``."""
    return {**controller_settings(getattr(opts, 'set', None) or []),
            **(getattr(opts, 'control', None) or {})}


def options(**values):
    """
    Return the options of a flight as the parser gives them, with ``values`` set.

    ``control`` is a dict of rudder_controller parameters (as ``--set`` gives); the rest
    are the parser's names (room, seed, cues, duration, degradation, output, lockstep,
    no_video). What a tool flies through the nodes without building a command line.
    """
    opts = parser().parse_args([])
    unknown = set(values) - set(vars(opts)) - {'control'}
    if unknown:
        raise TypeError(f'no flight option {sorted(unknown)}')
    for name, value in values.items():
        setattr(opts, name, value)
    return opts


def parser():
    """Return the argument parser."""
    ap = cli.ArgumentParser('demo', description=__doc__)
    ap.add_argument('--room', type=cli.room, default='office',
                    help='built-in room or a room JSON file')
    cli.flight_arguments(ap, lens=True)
    ap.add_argument('--seed', type=cli.non_negative_int, default=1)
    cli.cues_argument(ap)
    ap.add_argument('--output', default='demo_output')
    ap.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                    help='rudder_controller parameters, e.g. controller=paper or '
                         'adaptive.tau_max=2.5 (default: the installed params file)')
    ap.add_argument('--no-video', action='store_true',
                    help='write no flight.mp4 (the overlay beside a top view of the room)')
    ap.add_argument('--lockstep', action='store_true',
                    help='sim time: delfly_sim publishes /clock and waits for the answer to '
                         'every frame (deterministic, as fast as the pipeline)')
    return ap


@cli.entry_point('demo')
def main(argv=None):
    """Command-line entry point."""
    opts = parser().parse_args(argv)
    controller_settings(opts.set)         # a bad --set ends here, before any process starts
    run(opts)
    return 0


if __name__ == '__main__':
    sys.exit(main())
