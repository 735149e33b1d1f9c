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
The rudder controller: the synchroniser (which image, when) and a policy (what to do).

:class:`RudderController` takes the cues as they come (:meth:`update`: a cue of the
cue table, :mod:`delfly_avoid.cues`, by name) and, at :meth:`step`, asks its
:class:`~delfly_avoid.control.sync.ImageSync` for the image to decide and hands it to
the policy that ``config.controller`` names in the registry
(:mod:`~delfly_avoid.control.registry`: ``'paper'``, fig. 6, or ``'adaptive'``, or any
policy registered there). The synchronisation is the same for all; the policy says
which cues of the table beyond an image's own it needs (``Policy.needs``). Stale inputs
give command None (send nothing: the bridge hands the rudder back) and end a running
turn. A decision is never timed before the image it decides (a simulated clock arrives
on its own topic and may lag the cues by a message). Time is always given by the
caller. No rclpy.
"""

from . import registry
from .config import ControlConfig
from .decisions import Decision
from .policy import STRAIGHT, TURNING
from .sync import ImageSync


class RudderController:
    """
    Decide once per image: STRAIGHT -> TURNING -> STRAIGHT, and STALE without inputs.

    Setting :attr:`config` changes the thresholds at once, while a running turn keeps the
    shape it started with; a change of ``controller`` starts the new policy flying
    straight. :meth:`counters` gives the counters of both parts (``turns``,
    ``gate_blocks``, ``late_images``, ``appearance_waits`` ...).
    """

    STRAIGHT, TURNING, STALE = STRAIGHT, TURNING, 'stale'     # the states a decision has

    def __init__(self, config=None):
        config = config or ControlConfig()
        reason = config.check()
        if reason:
            raise ValueError(reason)
        self.sync = ImageSync(config)
        self.policy = None
        self._stale = True
        self.config = config

    @property
    def config(self):
        """Return the configuration in use."""
        return self._config

    @config.setter
    def config(self, cfg):
        self._config = cfg
        self.sync.config = cfg
        kind = registry.plugin(cfg.controller).policy
        if self.policy is None or type(self.policy) is not kind:
            self.policy = kind(cfg)
        self.policy.config = cfg
        self.sync.needs = self.policy.needs

    @property
    def state(self):
        """Return 'stale', else what the policy is doing: 'straight' or 'turning'."""
        return self.STALE if self._stale else self.policy.state

    @property
    def turns(self):
        """Return the turns the policy started."""
        return self.policy.turns

    @property
    def gate_blocks(self):
        """Return the detections the yaw-rate gate kept from starting a turn."""
        return self.policy.gate_blocks

    @property
    def values(self):
        """Return the newest value of every cue (NaN when none)."""
        return self.sync.values

    def counters(self):
        """Return the synchroniser's and the policy's counters, by name."""
        return {**self.sync.counters(), **self.policy.counters()}

    def update(self, name, stamp, values):
        """
        Record one cue of one image (the cue table's ``name``; stamp in s; its values).

        The one path of every cue, from the nodes' messages and from the in-process
        engine alike (:meth:`.sync.ImageSync.update`).

        Parameters
        ----------
        name : str
            A cue of the cue table (``flow``, ``appearance``, ``flow_halves`` ...).
        stamp : float
            Its image's capture stamp (s).
        values : tuple
            The cue's values, in the table's order.

        """
        self.sync.update(name, stamp, values)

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
        return self.sync.entropy_for(stamp)

    def detects(self, t):
        """
        Return the cues that fire on the image due at t, as a detection would (no turn).

        The same synchroniser and policy calls as :meth:`step`'s: the image that
        :meth:`.sync.ImageSync.next_image` hands on at ``t`` (s), judged by the policy's
        ``detects`` (which keeps what it keeps between images); [] when none is due. For
        the evaluation of recorded sequences (``evaluation/sequences.compute_cues``).

        Parameters
        ----------
        t : float
            The time now (s), on the clock of the cues' stamps.

        Returns
        -------
        list of str
            The cues that fire.

        """
        image = self.sync.next_image(t)
        return [] if image is None else list(self.policy.detects(image))

    def step(self, t):
        """
        Advance to time t and decide (a new detection only on a new image).

        Parameters
        ----------
        t : float
            The time now (s), on the clock of the cues' stamps.

        Returns
        -------
        Decision
            The rudder command in [-1, 1] (positive = left, REP 103; None = stale inputs:
            send nothing), the state, and the event of a turn that starts now.

        """
        sync, note = self.sync, ''
        back = sync.jumped_back(t)
        if back:
            note = f'time jumped back {back:.3f} s'
            if self.policy.abort():
                note += ': the running turn ended'
        stale = sync.stale_cues(t)
        if stale:
            self._stale = True
            self.policy.abort()
            return Decision(None, self.STALE, stale=stale, note=note, stamp=sync.decided)
        self._stale = False
        t = sync.newest_stamp(t)
        d = self.policy.decide(t, sync.next_image(t))
        d.note, d.stamp = note, sync.decided
        return d
