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
What every tool takes alike from the command line, and how each one ends.

* :class:`ArgumentParser`: argparse, with a bad argument said in one line.
* Argument types that refuse what cannot be meant: :func:`positive_float`,
  :func:`positive_int`, :func:`non_negative_int`, :func:`existing_path`, :func:`room`,
  :func:`seeds`.
* :func:`entry_point`: a tool's ``main`` as a console script: a user's mistake (a
  missing file, a bad room, a bad value) is one line on stderr and a non-zero exit, and
  Ctrl-C ends it with exit code 130, never with a traceback.
"""

import argparse
import functools
import json
import os
import sys

from ..base import params as P
from ..sim.world import load_room, RoomError
from ..vision.capture import SourceError


class UsageError(Exception):
    """A user's input that a tool cannot take; the message says which and why."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose errors are one line (the usage is in ``--help``)."""

    def __init__(self, prog, **kwargs):
        kwargs.setdefault('formatter_class', argparse.RawDescriptionHelpFormatter)
        super().__init__(prog=prog, **kwargs)

    def error(self, message):
        """Print ``prog: error: message`` as one line and exit 2."""
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def _number(text, kind, ok, what):
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or value != value or not ok(value):
        raise argparse.ArgumentTypeError(f'{what}, not {text!r}')
    return value


def positive_float(text):
    """Return a finite number above 0 (a duration, a rate); refuse anything else."""
    return _number(text, float, lambda v: 0 < v < float('inf'),
                   'takes a number above 0')


def non_negative_float(text):
    """Return a finite number of at least 0 (a strength, a margin)."""
    return _number(text, float, lambda v: 0 <= v < float('inf'),
                   'takes a number of at least 0')


def positive_int(text):
    """Return a whole number of at least 1 (a count of workers, jobs, trials)."""
    return _number(text, int, lambda v: v >= 1, 'takes a whole number of at least 1')


def non_negative_int(text):
    """Return a whole number of at least 0 (a seed)."""
    return _number(text, int, lambda v: v >= 0, 'takes a whole number of at least 0')


def existing_path(text):
    """Return a path that exists (a bag, a folder, a file); refuse one that does not."""
    if not os.path.exists(os.path.expanduser(text)):
        raise argparse.ArgumentTypeError(f'no such file or folder: {text!r}')
    return text


def room(text):
    """Return a room argument that loads (a built-in name or a room file)."""
    try:
        load_room(text)
    except RoomError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def entry_point(prog):
    """
    Wrap a tool's ``main(argv)`` for the command line; see the module docstring.

    Parameters
    ----------
    prog : str
        The tool's name, as ``ros2 run delfly_avoid PROG`` starts it.

    """
    def wrap(main):
        @functools.wraps(main)
        def wrapped(argv=None):
            try:
                return main(argv)
            except KeyboardInterrupt:
                print(f'{prog}: interrupted', file=sys.stderr, flush=True)
                return 130
            except (UsageError, RoomError, SourceError, OSError) as e:
                print(f'{prog}: error: {one_line(e)}', file=sys.stderr, flush=True)
                return 1
        return wrapped
    return wrap


def one_line(error):
    """Return an exception's message on one line."""
    text = str(error) or type(error).__name__
    return ' '.join(text.split())


def seeds(text):
    """
    Return the seeds of ``--seeds``: a count N (seeds 1..N), a range A-B, or A,B,C.

    For argparse's ``type=``: a malformed value is an ArgumentTypeError that says why.
    """
    text = str(text).strip()
    try:
        if ',' in text:
            out = [int(s) for s in text.split(',') if s.strip()]
        elif '-' in text[1:]:
            a, b = text.split('-', 1)
            out = list(range(int(a), int(b) + 1))
        else:
            out = list(range(1, int(text) + 1))
    except ValueError:
        out = None
    if not out or any(s < 0 for s in out):
        raise argparse.ArgumentTypeError(
            f'--seeds takes a count N (seeds 1..N), a range such as 9-16 or a list such as '
            f'1,4,7, not {text!r}')
    return out


def seed_range(values):
    """Return seeds as the shortest text ``seeds`` reads back (9-16, 1,4,7)."""
    values = list(values)
    if values == list(range(values[0], values[0] + len(values))):
        return f'{values[0]}-{values[-1]}' if len(values) > 1 else f'{values[0]},'
    return ','.join(str(s) for s in values)


def rooms(names):
    """
    Return {room name: what to load} for built-in names, room files and generated rooms.

    Results and folders carry the room's name (the file's ``name``); two rooms with the
    same name are refused, since their rows could not be told apart. A room that cannot
    be loaded is refused with the loader's reason. ``generated:[FAMILY:]SEEDS`` stands for
    the generated rooms of those seeds (SEEDS as ``--seeds`` takes them: ``0-199``,
    ``3,7``; one seed is one room), named ``FAMILY_SEED`` (:mod:`..sim.generator`).
    """
    out = {}
    for given in names:
        for spec, name in _expand(given):
            if name in out:
                raise SystemExit(f'--rooms: {spec!r} and {out[name]!r} are both called '
                                 f'{name!r}; give each room file its own "name"')
            out[name] = spec
    return out


def _expand(given):
    """Yield (what to load, room name) of one ``--rooms`` word."""
    from ..sim import generator
    if str(given).startswith(generator.PREFIX):
        head, _, tail = str(given).rpartition(':')
        try:
            numbers = [int(tail)] if tail.isdigit() else seeds(tail)
        except argparse.ArgumentTypeError:
            raise SystemExit(f'--rooms: {given!r}: generated rooms are generated:[FAMILY:]SEEDS'
                             ', SEEDS a range such as 0-199 or a list such as 3,7') from None
        for seed in numbers:
            try:
                seed, family = generator.parse_spec(f'{head}:{seed}')
            except ValueError as e:
                raise SystemExit(f'--rooms: {e}') from None
            yield generator.spec(seed, family), generator.name(seed, family)
        return
    try:
        yield given, load_room(given).name
    except RoomError as e:
        raise SystemExit(f'--rooms: {e}') from None


def flight_arguments(ap, per='flight', lens=False):
    """
    Add the options every flying tool shares: ``--duration`` and ``--degradation``.

    Their defaults are the simulated flight's (``sim.lockstep.FlightConfig``): 60 s, and
    the DelFly image degradation 0.5. ``lens``: also ``--lens`` (lens.LENSES), for the
    tools that fly it.
    """
    from ..vision.lens import LENSES
    from ..sim.lockstep import FlightConfig
    if lens:
        ap.add_argument('--lens', default=FlightConfig.lens, choices=sorted(LENSES),
                        help="the camera's lens: delfly (the 61.3 deg pinhole, default) or "
                             'wide (120 deg, equidistant: its distortion rendered and undone '
                             'by the optic flow)')
    ap.add_argument('--duration', type=positive_float, default=FlightConfig.duration,
                    help=f'seconds per {per} (default {FlightConfig.duration:g})')
    ap.add_argument('--degradation', type=non_negative_float,
                    default=FlightConfig.degradation,
                    help='strength of the DelFly image degradations, 0 = clean (default '
                         f'{FlightConfig.degradation:g})')
    return ap


class _Cues(argparse.Action):
    """--cues NAME [NAME ...]; the old option and the old names warn and still work."""

    OLD = ('--rule', '--rules')

    def __call__(self, parser, namespace, values, option_string=None):
        from ..control.config import cue_selection

        def warn(message):
            print(f'{parser.prog}: warning: {message}', file=sys.stderr)
        if option_string in self.OLD:
            warn(f'{option_string} is now --cues (the old name goes in the next release)')
        names = values if isinstance(values, list) else [values]
        names = [cue_selection(n, warn) for n in names]   # (argparse checked the choices)
        setattr(namespace, self.dest, names if isinstance(values, list) else names[0])


def cues_argument(ap, many=False):
    """
    Add ``--cues``: which cues the controller flies with (both, optic_flow, appearance, none).

    ``many``: several (default: all four), as the batch flies them; else one (default:
    both). ``--rule``/``--rules`` and the selection ``paper`` (now ``both``) are
    deprecated aliases, for one release.
    """
    from ..control.config import CUES, OLD_CUES
    ap.add_argument('--cues', '--rules' if many else '--rule', dest='cues', action=_Cues,
                    nargs='+' if many else None, choices=list(CUES) + list(OLD_CUES),
                    default=list(CUES) if many else 'both', metavar='CUES',
                    help='the cues the controller flies with: both, optic_flow, appearance '
                         'or none (no controller: the pilot flies straight); default: ' +
                         ('all four' if many else 'both'))
    return ap


def scheduler_argument(ap):
    """
    Add ``--scheduler ADDRESS``: fly on a Dask cluster's workers instead of local processes.

    Parameters
    ----------
    ap : argparse.ArgumentParser
        The tool's parser.

    """
    ap.add_argument('--scheduler', default='', metavar='ADDRESS',
                    help='a Dask scheduler (tcp://HOST:8786): fly the flights on its '
                    'workers (needs the optional extra: dask[distributed]); default: '
                    'local processes (--jobs)')


def controller_settings(items, option='--set'):
    """
    Return {name: value} of NAME=VALUE items: rudder_controller parameters, validated.

    A value is read as the parameter's type (a list as JSON); an unknown name or a bad
    value exits with the reason. A parameter's old name sets it, with a FutureWarning,
    for one release.
    """
    out = {}
    for item in items:
        name, sep, text = item.partition('=')
        try:
            spec = P.spec('rudder_controller', name)
        except KeyError:
            raise SystemExit(f'{option}: rudder_controller has no parameter {name!r}') from None
        if not sep:
            raise SystemExit(f'{option}: {item!r} is not NAME=VALUE')
        try:
            if spec.kind is list:
                value = json.loads(text)
            elif spec.kind is bool:
                value = {'true': True, 'false': False}[text.lower()]
            else:
                value = spec.kind(text)
        except (ValueError, KeyError):
            raise SystemExit(f'{option}: {name} takes a {spec.kind.__name__}, not '
                             f'{text!r}') from None
        reason = P.validate(spec, value)
        if reason:
            raise SystemExit(f'{option}: {reason}')
        out[spec.name] = value          # an old name (for one release) sets the new one
    return out
