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
What image_transport's compression does to the cues and the decisions.

    python3 -m delfly_avoid.tools.bench.compressed [--rooms office plain bookshelf
        generated:20000-20004] [--seeds 1] [--duration 30] [--quality 95 80]

A bag recorded on a real system often holds only ``camera/image_raw/compressed``. Each
in-process flight (the package's controller, the camera's cues) is flown once and its
frames kept; they are then given again to fresh cores and a fresh controller with their
stamps, as they are (raw), as PNG and as JPEG at each ``--quality``, the way the cue nodes
decode them (``image_transport:=compressed``). It prints, per encoding: the median
|delta tau_OF| / tau_OF and |delta entropy| (bit) against raw over the frames where both
have a value, the share of frames whose turn state (straight / turning) is raw's, and
the turns against raw's. The raw replay is the flight's own decisions (a check). The
figures are in docs/ground_station.md.
"""

import argparse
from dataclasses import replace
import sys

import numpy as np

from ..cli import rooms as room_specs, seeds as seed_list
from ...sim.lockstep import CameraPilot, FlightConfig, fly
from ...vision.images import from_compressed, to_compressed


class FramePilot(CameraPilot):
    """The camera's pilot, keeping every frame it sees (and its stamp)."""

    def __init__(self, cfg):
        super().__init__(cfg)
        self.frames = []

    def step(self, world, t):
        """Keep the frame, then fly it as the camera's pilot does."""
        self.frames.append((t, world.frame.copy()))
        return super().step(world, t)


class Recorded:
    """The (picklable) pilot factory that keeps the pilot it made: ``Recorded()(cfg)``."""

    def __call__(self, cfg):
        """Return the flight's pilot, kept as :attr:`pilot`."""
        self.pilot = FramePilot(cfg)
        return self.pilot


def decode_as(gray, kind, quality=95):
    """
    Return a frame as the cue nodes get it through a compressed stream.

    Parameters
    ----------
    gray : ndarray of uint8
        The frame.
    kind : str
        'raw', 'png' or 'jpeg'.
    quality : int
        The JPEG quality.

    Returns
    -------
    ndarray of uint8
        The decoded frame.

    """
    if kind == 'raw':
        return gray
    fmt, data = to_compressed(gray, kind, quality)

    class Msg:
        pass
    msg = Msg()
    msg.format, msg.data = fmt, data
    return from_compressed(msg)


class _Frame:
    """The one thing of a World that the camera's pilot reads: the newest frame."""

    frame = None


def replay(cfg, frames, kind='raw', quality=95):
    """
    Give recorded frames to a fresh camera pilot (its cores and controller); return series.

    Parameters
    ----------
    cfg : FlightConfig
        The flight's config (its cores' settings and seed).
    frames : list of (float, ndarray)
        (stamp s, frame) in order.
    kind, quality
        As :func:`decode_as`.

    Returns
    -------
    dict of ndarray
        ``tau`` (s), ``entropy`` (bit), ``turning`` (bool) a frame, and ``turns`` (int).

    """
    pilot, world = CameraPilot(cfg), _Frame()
    n = len(frames)
    tau, entropy, turning = np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, bool)
    turns = 0
    for k, (t, raw) in enumerate(frames):
        world.frame = decode_as(raw, kind, quality)
        _command, turning[k], event, cues = pilot.step(world, t)
        tau[k], entropy[k] = cues['tau'], cues['entropy']
        turns += event is not None
    return {'tau': tau, 'entropy': entropy, 'turning': turning, 'turns': turns}


def compare(rooms, seeds, duration=30.0, qualities=(95, 80), control=None):
    """
    Return one row per encoding: the cues' and the decisions' differences from raw.

    Parameters
    ----------
    rooms : list of str
        Room specs.
    seeds : list of int
        Seeds flown in every room.
    duration : float
        Each flight's time (s).
    qualities : sequence of int
        The JPEG qualities compared.
    control : dict, optional
        rudder_controller parameters.

    Returns
    -------
    list of dict
        ``encoding``, ``tau_rel`` (median |delta tau| / tau), ``entropy_bit`` (median
        |delta entropy|), ``same_state`` (share of frames), ``turns`` and ``raw_turns``,
        and ``own`` (the raw replay gave the flight's own turns, every flight).

    """
    kinds = [('raw', 95), ('png', 95)] + [('jpeg', q) for q in qualities]
    acc = {k: {'tau': [], 'entropy': [], 'same': [], 'turns': 0} for k in kinds}
    raw_turns, own = 0, True
    for spec in rooms:
        for seed in seeds:
            cfg = FlightConfig(room=spec, seed=seed, duration=duration,
                               control=dict(control or {}))
            keep = Recorded()
            flight = fly(replace(cfg, pilot=keep))
            base = replay(cfg, keep.pilot.frames)
            own &= base['turns'] == len(flight.turns)
            raw_turns += base['turns']
            for kind in kinds:
                got = base if kind == ('raw', 95) else replay(cfg, keep.pilot.frames, *kind)
                a = acc[kind]
                ok = np.isfinite(got['tau']) & np.isfinite(base['tau']) & (base['tau'] > 0)
                a['tau'] += list(np.abs(got['tau'][ok] - base['tau'][ok]) / base['tau'][ok])
                ok = np.isfinite(got['entropy']) & np.isfinite(base['entropy'])
                a['entropy'] += list(np.abs(got['entropy'][ok] - base['entropy'][ok]))
                a['same'].append(float(np.mean(got['turning'] == base['turning'])))
                a['turns'] += got['turns']
    rows = []
    for (kind, q), a in acc.items():
        rows.append({'encoding': kind if kind != 'jpeg' else f'jpeg {q}',
                     'tau_rel': float(np.median(a['tau'])) if a['tau'] else np.nan,
                     'entropy_bit': float(np.median(a['entropy'])) if a['entropy'] else np.nan,
                     'same_state': float(np.mean(a['same'])), 'turns': a['turns'],
                     'raw_turns': raw_turns, 'own': own})
    return rows


def markdown(rows):
    """Return the lines of a Markdown table of :func:`compare`'s rows."""
    lines = ['| encoding | median delta tau_OF / tau_OF | median delta entropy (bit) | '
             "frames in raw's turn state | turns (raw's) |", '|---|---|---|---|---|']
    for r in rows:
        lines.append(f'| {r["encoding"]} | {r["tau_rel"]:.4f} | {r["entropy_bit"]:.4f} | '
                     f'{r["same_state"]:.3f} | {r["turns"]} ({r["raw_turns"]}) |')
    return lines


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rooms', nargs='+',
                    default=['office', 'plain', 'bookshelf', 'generated:20000-20004'])
    ap.add_argument('--seeds', type=seed_list, default=[1])
    ap.add_argument('--duration', type=float, default=30.0)
    ap.add_argument('--quality', type=int, nargs='+', default=[95, 80])
    args = ap.parse_args(argv)
    rooms = list(room_specs(args.rooms).values())
    print(f'{len(rooms)} rooms x seeds {args.seeds}, {args.duration:.0f} s each\n')
    rows = compare(rooms, args.seeds, args.duration, args.quality)
    for line in markdown(rows):
        print(line, flush=True)
    if not rows[0]['own']:
        print('the raw replay did not give the flights their own turns', flush=True)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
