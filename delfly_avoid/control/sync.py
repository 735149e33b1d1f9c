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

Cues come in per image, each with its image's capture stamp: :meth:`ImageSync.update_flow`
takes tau_OF, sigma_OF and the yaw rate of one image together, :meth:`update_sides` the
time-to-impact of its two halves, :meth:`update_entropy` the TMG of one image.
:meth:`next_image` gives at most one image per stamp to decide: the newest optic-flow
image while optic flow is fresh (under the appearance rule too: its yaw rate gates), else
the newest entropy image. Its entropy is the newest one stamped within ``input_timeout``
before it. An image older than one already decided (reordered delivery) is not decided.
Staleness is judged by stamps against the time given, on one clock.

With ``appearance_rate_hz`` > 0, the decision of an optic-flow image waits for that
image's own entropy when texton_entropy processes it: the same RateGate on the same
stamps says which images those are. For the half cues in :attr:`ImageSync.needs` (set
from the policy's declaration), it waits for the image's optic-flow halves
(``tau_halves``: optic_flow/sides) and for the appearance halves of the entropy it is
decided with (``entropy_halves``: appearance/sides), each once one has come (a node that
sends none leaves those halves unknown, NaN; with ``appearance_rate_hz`` > 0 they are
awaited from the first image on, until :attr:`ImageSync.HALVES_GIVE_UP` images were
given up with none of them heard of). Decisions then depend on the stamps only,
never on which message arrives first (lock-step simulation, replay at any speed). An
image still waiting when a newer one arrives is given up (``appearance_given_up``).
No rclpy.
"""

import math

from .decisions import Image
from ..timing import RateGate

NAN = math.nan


class ImageSync:
    """The newest cues of each kind, by stamp, and which image is due for a decision."""

    ENTROPY_HISTORY = 64           # recent entropy samples kept for reordered delivery
    SIDES_HISTORY = 16             # recent side cues kept, by stamp
    # lock-step: images given up for half cues never heard of before the node is taken to
    # send none (until then the first images wait for them too, whatever arrives first)
    HALVES_GIVE_UP = 3

    def __init__(self, config):
        self.config = config
        self.needs = frozenset()       # HALF_CUES to wait for (the policy's)
        self.flow = None               # (stamp, tau, tau_sigma, yaw_rate) of the newest image
        self.entropies = []            # [(stamp, entropy)], in stamp order
        self.sides = {}                # stamp -> (tau_left, tau_right)
        self.entropy_sides = {}        # stamp -> (entropy_left, entropy_right)
        self.decided = None            # stamp of the last image decided
        self.time_jumps = 0
        self.late_images = 0           # optic-flow images older than one decided
        self.appearance_waits = 0      # images whose decision waited for their entropy
        self.appearance_given_up = 0   # ... and were overtaken by a newer image
        self.sides_waits = 0           # images whose decision waited for their halves
        self._gate = None              # (rate, RateGate, {stamp: due}): texton_entropy's
        self._flow_due = False         # the newest flow image has an entropy coming
        self._waiting = None           # stamp of the image waiting for a part
        self._sides_seen = False       # until the first sides message, none is awaited
        self._entropy_sides_seen = False
        self._waiting_unseen = False   # the waiting image waits for halves never heard of
        self._unseen_given_up = 0      # images given up while they waited for such halves
        self._last_t = None

    def counters(self):
        """Return the synchroniser's counters, by name."""
        return {'time_jumps': self.time_jumps, 'late_images': self.late_images,
                'appearance_waits': self.appearance_waits,
                'appearance_given_up': self.appearance_given_up,
                'sides_waits': self.sides_waits}

    @property
    def values(self):
        """Return the newest value of every cue (NaN when none)."""
        tau, sigma, yaw = self.flow[1:] if self.flow else (NAN,) * 3
        entropy = self.entropies[-1][1] if self.entropies else NAN
        return {'tau': tau, 'tau_sigma': sigma, 'yaw_rate': yaw, 'entropy': entropy}

    def _entropy_due(self, stamp):
        """
        Return whether texton_entropy processes the image of ``stamp`` (its rate gate).

        The replica of texton_entropy's gate starts at the first entropy received, the
        first frame that texton_entropy processed (its gate is due on its first frame), and
        then sees every newer stamp the controller hears of, optic flow and entropy in
        stamp order: so it keeps texton_entropy's phase even when optic-flow images were
        lost. Until the first entropy, nothing is known to be coming.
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

    def update_flow(self, stamp, tau, tau_sigma, yaw_rate):
        """Record one image's optic-flow cues (NaN = no estimate); stamp in s."""
        stamp = float(stamp)
        if self.flow is not None and stamp <= self.flow[0]:
            self.late_images += 1
            return
        if self._waiting is not None:
            self.appearance_given_up += 1
            self._unseen_given_up += self._waiting_unseen
            self._waiting = None
        self.flow = (stamp, float(tau), float(tau_sigma), float(yaw_rate))
        self._flow_due = self._entropy_due(stamp)

    def update_sides(self, stamp, tau_left, tau_right):
        """Record the time-to-impact (s) of one image's left and right halves."""
        self._sides_seen = True
        self._keep(self.sides, stamp, tau_left, tau_right)

    def update_entropy_sides(self, stamp, entropy_left, entropy_right):
        """Record the TMG entropy (bits) of one image's left and right halves."""
        self._entropy_sides_seen = True
        self._keep(self.entropy_sides, stamp, entropy_left, entropy_right)

    def _keep(self, history, stamp, left, right):
        history[float(stamp)] = (float(left), float(right))
        while len(history) > self.SIDES_HISTORY:
            del history[min(history)]

    def update_entropy(self, stamp, entropy):
        """Record one image's TMG entropy (bits, NaN = none); stamp in s."""
        stamp, hist = float(stamp), self.entropies
        self._seed_gate(stamp)
        if hist and stamp <= hist[-1][0]:
            if any(s == stamp for s, _ in hist):
                return
            hist.append((stamp, float(entropy)))
            hist.sort(key=lambda item: item[0])
        else:
            hist.append((stamp, float(entropy)))
        del hist[:-self.ENTROPY_HISTORY]

    def _entropy_sample(self, stamp):
        """Return (stamp, entropy) of the newest entropy in [stamp - input_timeout, stamp]."""
        for s, h in reversed(self.entropies):
            if s <= stamp:
                return (s, h) if stamp - s <= self.config.input_timeout else None
        return None

    def entropy_for(self, stamp):
        """Return the newest entropy with a stamp in [stamp - input_timeout, stamp]."""
        sample = self._entropy_sample(stamp)
        return NAN if sample is None else sample[1]

    def stale_cues(self, t):
        """Return the required cue sources whose newest image is older than input_timeout."""
        timeout, stale = self.config.input_timeout, []
        if self.config.use_optic_flow and (self.flow is None or t - self.flow[0] > timeout):
            stale.append('optic_flow')
        if self.config.use_appearance and (
                not self.entropies or t - self.entropies[-1][0] > timeout):
            stale.append('appearance')
        return stale

    def jumped_back(self, t):
        """Return how far (s) time ran back since the last call, else 0; forget the future."""
        last, self._last_t = self._last_t, t
        if last is None or t >= last:
            return 0.0
        self.time_jumps += 1
        # cues stamped after t lie in the future now: forget them
        if self.flow is not None and self.flow[0] > t:
            self.flow = None
            self._waiting = None
        self.entropies = [(s, h) for s, h in self.entropies if s <= t]
        self.sides = {s: v for s, v in self.sides.items() if s <= t}
        self.entropy_sides = {s: v for s, v in self.entropy_sides.items() if s <= t}
        if self.decided is not None and self.decided > t:
            self.decided = None
        self._gate = None
        return last - t

    def newest_stamp(self, t):
        """Return t, or the newest stamp heard of when later (a sim clock may lag)."""
        return max([t] + ([self.flow[0]] if self.flow else []) +
                   ([self.entropies[-1][0]] if self.entropies else []))

    def _expected(self, seen):
        """
        Return whether half cues are on the way: once one has come, or in lock-step.

        With ``appearance_rate_hz`` > 0 (lock-step, replay) the first images wait for them
        as well, so that whichever message of an image arrives first its decision is the
        same, until HALVES_GIVE_UP images were given up without any (a node sends none).
        """
        return seen or (self.config.appearance_rate_hz > 0 and
                        self._unseen_given_up < self.HALVES_GIVE_UP)

    def _missing(self, stamp, due):
        """Return the parts of the image of ``stamp`` still on the way (empty: complete)."""
        missing = []
        if due and not any(s == stamp for s, _ in self.entropies):
            missing.append('entropy')
        self._waiting_unseen = False
        if 'tau_halves' in self.needs and self._expected(self._sides_seen) and \
                stamp not in self.sides:
            missing.append('sides')
            self._waiting_unseen |= not self._sides_seen
        if 'entropy_halves' in self.needs and self._expected(self._entropy_sides_seen):
            used = (stamp, None) if due else self._entropy_sample(stamp)
            if used is not None and used[0] not in self.entropy_sides:
                missing.append('entropy sides')
                self._waiting_unseen |= not self._entropy_sides_seen
        return missing

    def _wait(self, stamp, missing):
        """Count the image of ``stamp`` as waiting for its missing parts; return None."""
        if self._waiting != stamp and (self.decided is None or stamp > self.decided):
            self._waiting = stamp
            if 'entropy' in missing:
                self.appearance_waits += 1
            else:
                self.sides_waits += 1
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
            The cues of the image due (tau, sigma s; yaw rate rad/s; entropy bit; the halves),
            or None when no new image is complete.

        """
        cfg = self.config
        if cfg.use_optic_flow or (self.flow is not None and
                                  t - self.flow[0] <= cfg.input_timeout):
            if self.flow is None:
                return None
            stamp, tau, sigma, yaw = self.flow
            missing = self._missing(stamp, self._flow_due)
        else:                                          # the appearance rule, no optic flow
            if not self.entropies:
                return None
            stamp = self.entropies[-1][0]
            tau = sigma = yaw = NAN
            missing = self._missing(stamp, True)
        if missing:
            return self._wait(stamp, missing)          # its parts are on the way
        if self.decided is not None and stamp <= self.decided:
            return None
        self._waiting = None
        self.decided = stamp
        sample = self._entropy_sample(stamp)
        entropy, entropy_halves = NAN, (NAN, NAN)
        if sample is not None:
            entropy, entropy_halves = sample[1], self.entropy_sides.get(sample[0], (NAN, NAN))
        return Image(stamp, tau, sigma, yaw, entropy, *self.sides.get(stamp, (NAN, NAN)),
                     *entropy_halves)
