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
Which image is decided, and when: stamps, staleness and the lock-step bookkeeping.

Every cue comes in through one path, :meth:`ImageSync.update` (the cue's name in the cue
table, :mod:`delfly_avoid.cues`, its image's capture stamp, its values), and the table's
``sync`` says how it is matched to the image decided:

* the DECIDED cue (optic_flow/cues): one per image; the newest image is the one due;
* the SAMPLED cue (appearance/cues): the newest one stamped within ``input_timeout``
  before the image decided;
* a ``with:NAME`` cue (the halves, a column profile): computed from the same frame as cue
  NAME, matched by that frame's stamp.

:meth:`next_image` gives at most one image per stamp to decide: the newest DECIDED image
while it is fresh (under the appearance rule too: its yaw rate gates), else the newest
SAMPLED image. An image older than one already decided (reordered delivery) is not
decided. Staleness is judged by stamps against the time given, on one clock.

With ``appearance_rate_hz`` > 0, the decision of an image waits for that image's own
SAMPLED cue when texton_entropy processes it: the same RateGate on the same stamps says
which images those are. For the ``with:`` cues in :attr:`ImageSync.needs` (set from the
policy's declaration), it waits for the ones of its frame (of the DECIDED image, or of
the SAMPLED cue it is decided with), each once one has come (a node that sends none leaves
them unknown, NaN; with ``appearance_rate_hz`` > 0 they are awaited from the first image
on, until :attr:`ImageSync.HALVES_GIVE_UP` images were given up with none of them heard
of). Decisions then depend on the stamps only, never on which message arrives first
(lock-step simulation, replay at any speed). An image still waiting when a newer one
arrives is given up (``appearance_given_up``). No rclpy.
"""

import math

import numpy as np

from .decisions import Image
from .. import cues as C
from ..base.timing import RateGate

NAN = math.nan


def _value(v):
    """Return a cue value as a float, or a profile's values as a float array."""
    return float(v) if np.ndim(v) == 0 else np.asarray(v, float)


class ImageSync:
    """The newest cues of each kind, by stamp, and which image is due for a decision."""

    ENTROPY_HISTORY = 64           # recent SAMPLED cues kept for reordered delivery
    HALVES_HISTORY = 16            # recent with: cues kept, by stamp
    # lock-step: images given up for with: cues never heard of before the node is taken to
    # send none (until then the first images wait for them too, whatever arrives first)
    HALVES_GIVE_UP = 3

    def __init__(self, config):
        self.config = config
        self.table = dict(C.TABLE)     # the cue table as it stands (a test may add a row)
        self.driver = next(c for c in self.table.values() if c.sync == C.DECIDED)
        self.sampled = next(c for c in self.table.values() if c.sync == C.SAMPLED)
        self.partners = [c for c in self.table.values() if c.partner]
        self.needs = frozenset()       # with: cues to wait for (the policy's)
        self.flow = None               # (stamp, values) of the newest DECIDED image
        self.entropies = []            # [(stamp, values)] of the SAMPLED cue, stamp order
        self.halves = {c.name: {} for c in self.partners}   # cue -> {stamp: values}
        self.decided = None            # stamp of the last image decided
        self.time_jumps = 0
        self.late_images = 0           # DECIDED images older than one decided
        self.appearance_waits = 0      # images whose decision waited for their entropy
        self.appearance_given_up = 0   # ... and were overtaken by a newer image
        self.halves_waits = 0          # images whose decision waited for with: cues
        self._gate = None              # (rate, RateGate, {stamp: due}): texton_entropy's
        self._flow_due = False         # the newest DECIDED image has its SAMPLED coming
        self._waiting = None           # stamp of the image waiting for a part
        self._seen = set()             # the with: cues heard of (until then none awaited)
        self._waiting_unseen = False   # the waiting image waits for cues never heard of
        self._unseen_given_up = 0      # images given up while they waited for such cues
        self._last_t = None

    def counters(self):
        """Return the synchroniser's counters, by name."""
        return {'time_jumps': self.time_jumps, 'late_images': self.late_images,
                'appearance_waits': self.appearance_waits,
                'appearance_given_up': self.appearance_given_up,
                'halves_waits': self.halves_waits}

    @property
    def values(self):
        """Return the newest value of the DECIDED and the SAMPLED cues (NaN when none)."""
        flow = self.flow[1] if self.flow else C.nan_values(self.driver)
        sampled = self.entropies[-1][1] if self.entropies else C.nan_values(self.sampled)
        return {**dict(zip(self.driver.values, flow)),
                **dict(zip(self.sampled.values, sampled))}

    def _entropy_due(self, stamp):
        """
        Return whether texton_entropy processes the image of ``stamp`` (its rate gate).

        The replica of texton_entropy's gate starts at the first SAMPLED cue received, the
        first frame that texton_entropy processed (its gate is due on its first frame), and
        then sees every newer stamp the controller hears of, DECIDED and SAMPLED in stamp
        order: so it keeps texton_entropy's phase even when optic-flow images were lost.
        Until the first SAMPLED cue, nothing is known to be coming.
        """
        rate = self.config.appearance_rate_hz
        if rate <= 0:                     # (with the appearance rule off too: the
            self._gate = None             # entropy an event reports is then exact)
            return False
        if self._gate is None or self._gate[0] != rate:
            return False
        _rate, gate, fed = self._gate
        if stamp in fed:
            return fed[stamp]
        if stamp < max(fed):
            return False                  # older than the schedule: nothing is coming
        fed[stamp] = gate.due(stamp)
        while len(fed) > 8:
            del fed[min(fed)]
        return fed[stamp]

    def _seed_gate(self, stamp):
        """Start the gate replica at texton_entropy's first processed frame; feed it."""
        rate = self.config.appearance_rate_hz
        if rate > 0 and (self._gate is None or self._gate[0] != rate):
            gate = RateGate(rate)
            self._gate = (rate, gate, {stamp: gate.due(stamp)})
        else:
            self._entropy_due(stamp)

    def update(self, name, stamp, values):
        """
        Record one cue of one image: the one path of every cue.

        Parameters
        ----------
        name : str
            The cue's name in the cue table (``'flow'``, ``'appearance_halves'`` ...).
        stamp : float
            The capture stamp of its image (s).
        values : sequence
            The cue's values in the table's order (``Cue.values``; NaN = no estimate; a
            column cue's values are arrays).

        """
        cue = self.table[name]
        stamp, values = float(stamp), tuple(_value(v) for v in values)
        if len(values) != len(cue.values):
            raise ValueError(f'cue {name!r} has {len(cue.values)} values '
                             f'{cue.values}, not {len(values)}')
        if cue.sync == C.DECIDED:
            self._update_decided(stamp, values)
        elif cue.sync == C.SAMPLED:
            self._update_sampled(stamp, values)
        else:
            self._seen.add(name)
            history = self.halves[name]
            history[stamp] = values
            while len(history) > self.HALVES_HISTORY:
                del history[min(history)]

    def _update_decided(self, stamp, values):
        if self.flow is not None and stamp <= self.flow[0]:
            self.late_images += 1
            return
        if self._waiting is not None:
            self.appearance_given_up += 1
            self._unseen_given_up += self._waiting_unseen
            self._waiting = None
        self.flow = (stamp, values)
        self._flow_due = self._entropy_due(stamp)

    def _update_sampled(self, stamp, values):
        hist = self.entropies
        self._seed_gate(stamp)
        if hist and stamp <= hist[-1][0]:
            if any(s == stamp for s, _ in hist):
                return
            hist.append((stamp, values))
            hist.sort(key=lambda item: item[0])
        else:
            hist.append((stamp, values))
        del hist[:-self.ENTROPY_HISTORY]

    def _entropy_sample(self, stamp):
        """Return (stamp, values) of the newest SAMPLED in [stamp - input_timeout, stamp]."""
        for s, h in reversed(self.entropies):
            if s <= stamp:
                return (s, h) if stamp - s <= self.config.input_timeout else None
        return None

    def entropy_for(self, stamp):
        """
        Return the newest entropy with a stamp in [stamp - input_timeout, stamp].

        Parameters
        ----------
        stamp : float
            An image's capture stamp (s).

        Returns
        -------
        float
            The TMG entropy (bit), NaN when none is that recent.

        """
        sample = self._entropy_sample(stamp)
        return NAN if sample is None else sample[1][0]

    def stale_cues(self, t):
        """
        Return the required cue sources whose newest image is older than input_timeout.

        Parameters
        ----------
        t : float
            The time now (s).

        Returns
        -------
        list of str
            The stale sources' names.

        """
        timeout, stale = self.config.input_timeout, []
        if self.config.use_optic_flow and (self.flow is None or t - self.flow[0] > timeout):
            stale.append(self.driver.source)
        if self.config.use_appearance and (
                not self.entropies or t - self.entropies[-1][0] > timeout):
            stale.append(self.sampled.source)
        return stale

    def jumped_back(self, t):
        """
        Return how far (s) time ran back since the last call, else 0; forget the future.

        Parameters
        ----------
        t : float
            The time now (s).

        Returns
        -------
        float
            How far it ran back (s), 0 if it did not.

        """
        last, self._last_t = self._last_t, t
        if last is None or t >= last:
            return 0.0
        self.time_jumps += 1
        # cues stamped after t lie in the future now: forget them
        if self.flow is not None and self.flow[0] > t:
            self.flow = None
            self._waiting = None
        self.entropies = [(s, h) for s, h in self.entropies if s <= t]
        self.halves = {name: {s: v for s, v in history.items() if s <= t}
                       for name, history in self.halves.items()}
        if self.decided is not None and self.decided > t:
            self.decided = None
        self._gate = None
        return last - t

    def newest_stamp(self, t):
        """
        Return t, or the newest stamp heard of when later (a sim clock may lag).

        Parameters
        ----------
        t : float
            The time now (s).

        Returns
        -------
        float
            The time to decide at (s).

        """
        return max([t] + ([self.flow[0]] if self.flow else []) +
                   ([self.entropies[-1][0]] if self.entropies else []))

    def _expected(self, name):
        """
        Return whether a with: cue is on the way: once one has come, or in lock-step.

        With ``appearance_rate_hz`` > 0 (lock-step, replay) the first images wait for them
        as well, so that whichever message of an image arrives first its decision is the
        same, until HALVES_GIVE_UP images were given up without any (a node sends none).
        """
        return name in self._seen or (self.config.appearance_rate_hz > 0 and
                                      self._unseen_given_up < self.HALVES_GIVE_UP)

    def _frame_of(self, cue, stamp, due):
        """Return the stamp of the frame a with: cue of the image of ``stamp`` comes from."""
        if cue.partner != self.sampled.name:
            return stamp
        used = (stamp, None) if due else self._entropy_sample(stamp)
        return None if used is None else used[0]

    def _missing(self, stamp, due):
        """Return the parts of the image of ``stamp`` still on the way (empty: complete)."""
        missing = []
        if due and not any(s == stamp for s, _ in self.entropies):
            missing.append(self.sampled.name)
        self._waiting_unseen = False
        for cue in self.partners:
            if cue.name not in self.needs or not self._expected(cue.name):
                continue
            frame = self._frame_of(cue, stamp, due)
            if frame is not None and frame not in self.halves[cue.name]:
                missing.append(cue.name)
                self._waiting_unseen |= cue.name not in self._seen
        return missing

    def _wait(self, stamp, missing):
        """Count the image of ``stamp`` as waiting for its missing parts; return None."""
        if self._waiting != stamp and (self.decided is None or stamp > self.decided):
            self._waiting = stamp
            if self.sampled.name in missing:
                self.appearance_waits += 1
            else:
                self.halves_waits += 1
        return None

    def next_image(self, t):
        """
        Return the Image to decide at time t, or None; it is marked decided.

        Parameters
        ----------
        t : float
            The time now (s), on the cues' clock.

        Returns
        -------
        Image or None
            The values of every cue of the table for the image due (tau, sigma s; yaw rate
            rad/s; entropy bit; the halves ...), or None when no new image is complete.

        """
        cfg = self.config
        if cfg.use_optic_flow or (self.flow is not None and
                                  t - self.flow[0] <= cfg.input_timeout):
            if self.flow is None:
                return None
            stamp, own = self.flow
            missing = self._missing(stamp, self._flow_due)
        else:                                          # the appearance rule, no optic flow
            if not self.entropies:
                return None
            stamp, own = self.entropies[-1][0], C.nan_values(self.driver)
            missing = self._missing(stamp, True)
        if missing:
            return self._wait(stamp, missing)          # its parts are on the way
        if self.decided is not None and stamp <= self.decided:
            return None
        self._waiting = None
        self.decided = stamp
        sample = self._entropy_sample(stamp)
        values = dict(zip(self.driver.values, own))
        frames = {self.driver.name: stamp, self.sampled.name: None}
        values.update(zip(self.sampled.values, C.nan_values(self.sampled)))
        if sample is not None:
            values.update(zip(self.sampled.values, sample[1]))
            frames[self.sampled.name] = sample[0]
        for cue in self.partners:
            frame = frames.get(cue.partner)
            got = self.halves[cue.name].get(frame) if frame is not None else None
            values.update(zip(cue.values, C.nan_values(cue) if got is None else got))
        return Image(stamp, cfg.fov_horizontal_deg, **values)
