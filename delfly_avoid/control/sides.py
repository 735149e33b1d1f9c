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
The adaptive turn's side rules, as plug-ins: which way a turn goes.

A side rule is a class registered under its name in :data:`SIDE_RULES`;
``adaptive.side_rule`` picks one. It owns its state (what it has seen) and its own
parameters: its rows (``params``, names local to it) appear under its name in the
policy's namespace (``adaptive.<rule>.<parameter>``, nav2's plugin pattern), its search
space (``space``) in the tuner's, and its values reach it as ``self.own``
(:func:`~delfly_avoid.base.plugins.settings`; ``self.cfg`` is the policy's config). The
policy asks it, image by image and at a turn's start:

* :meth:`SideRule.observe`: every image the policy decides on;
* :meth:`SideRule.at_turn_start`: once a detection starts a turn (past the yaw gate);
* :meth:`SideRule.choose`: the side, (sign, why) with sign -1 right / +1 left (REP 103),
  or None for the fall-back (:func:`.halves.fall_back`: the nearer optic-flow half, the plainer
  appearance half, else the last side): a rule whose :attr:`~SideRule.fixed` is True
  chooses before a chained or kept side is considered;
* :meth:`SideRule.values`: what the turn's avoidance/event reports of it;
* :meth:`SideRule.reset`: stale inputs, time running backwards.

A new rule is one class and one :func:`register_side_rule` line: its rows reach the
node, ``config/delfly_avoid.yaml`` and docs/nodes.md, its summary the ``side_rule``
parameter's description, its space the tuner's, with no other edit. No rclpy.
"""

import math

from .memory import HeadingMemory, nearness
from .polar_map import MovingMap, PolarMap
from .policy import Range
from ..base.plugins import Registry
from ..base.spec import Param


class SideRule:
    """The protocol, and the rule that chooses nothing of its own (``away``)."""

    name = 'away'
    summary = 'turn away from the nearer image half'
    params = ()               # its own rows (Param, local names), under adaptive.<name>.
    space = {}                # the tuner's ranges of its own parameters ({name: Range})
    fixed = False             # chooses before a chained or kept side
    needs_halves = True       # the decision waits for the image halves
    needs_cues = frozenset()  # ... and for these cues of the cue table

    def __init__(self, cfg, own):
        self.cfg, self.own = cfg, own

    def configure(self, cfg, own):
        """
        Take the policy's (new) config and the rule's own values; what it saw stays.

        Parameters
        ----------
        cfg : AdaptiveConfig
            The policy's config.
        own : types.SimpleNamespace
            The rule's own values, by its rows' names.

        """
        self.cfg, self.own = cfg, own

    def observe(self, image):
        """
        See one image the policy decides on.

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        """

    def at_turn_start(self):
        """Take what the turn's side and event need, once a turn starts."""

    def choose(self, image, last_sign):
        """
        Return (sign, why), or None for the policy's fall-back.

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).
        last_sign : int
            The last turn's side: -1 right, +1 left, 0 none yet.

        Returns
        -------
        tuple or None
            (sign, why).

        """
        return None

    def values(self):
        """Return what the turn's event reports of the rule (name -> value)."""
        return {}

    def goes_on(self, image, persists, sign):
        """
        Return whether a running turn goes on past its least length, at this image.

        ``persists``: the policy's own answer (its images still fire the clear rule);
        ``sign``: the turn's side. The rule's own turn end, or the policy's (this one).

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).
        persists : bool
            The policy's own answer.
        sign : int
            The turn's side: -1 right, +1 left.

        Returns
        -------
        bool
            Whether the turn goes on.

        """
        return persists

    def turn_limit(self, turn_max_s):
        """
        Return the longest a turn may last (s): the policy's turn_max_s, or the rule's.

        Parameters
        ----------
        turn_max_s : float
            The policy's longest turn (s).

        Returns
        -------
        float
            The longest this turn may last (s).

        """
        return turn_max_s

    def reset(self):
        """Forget what was seen."""


class Right(SideRule):
    """Always to the right, as the paper's c = -0.8."""

    name = 'right'
    summary = 'always to the right, as the paper'
    fixed = True
    needs_halves = False

    def choose(self, image, last_sign):
        """Return the right, always."""
        return -1, 'fixed'


class Open(SideRule):
    """
    To the side that has looked more open over the recent images.

    Each image's evidence is (nearness left - right, 1/s) + ``entropy_weight`` x (TMG
    right - left, bits), either part left out where a half has none; the average is
    exponential with time constant ``window_s`` on the capture stamps. > 0: the left has
    been nearer (turn right).
    """

    name = 'open'
    summary = 'to the side that has looked more open (both cues, averaged)'
    params = (
        Param('window_s', 1.0,
              'Adaptive, side rule open: the time constant of the average of the side '
              'evidence over the recent images.', lo=0.01, hi=60.0, unit='s',
              old='side_window_s'),
        Param('entropy_weight', 0.5,
              'Adaptive, side rule open: the weight of the TMG difference of the halves '
              'against their nearness difference; 0 = optic flow alone.', lo=0.0, hi=100.0,
              unit='1/(s bit)', old='side_entropy_weight'),
    )
    space = {'window_s': Range(0.2, 4.0), 'entropy_weight': Range(0.0, 2.0)}

    def __init__(self, cfg, own):
        super().__init__(cfg, own)
        self.reset()

    def reset(self):
        """Forget the evidence."""
        self.value, self.stamp = 0.0, None

    def observe(self, image):
        """Add one image's evidence; an image older than the last one is ignored."""
        parts = []
        left, right = nearness(image.tau_left), nearness(image.tau_right)
        if math.isfinite(left) and math.isfinite(right):
            parts.append(left - right)
        h_left, h_right = image.entropy_left, image.entropy_right
        weight = self.own.entropy_weight
        if weight > 0 and math.isfinite(h_left) and math.isfinite(h_right):
            parts.append(weight * (h_right - h_left))
        if not parts or (self.stamp is not None and image.stamp <= self.stamp):
            return
        dt = 1.0 / 30 if self.stamp is None else image.stamp - self.stamp
        a = 1.0 - math.exp(-dt / self.own.window_s)
        self.value += a * (sum(parts) - self.value)
        self.stamp = image.stamp

    def choose(self, image, last_sign):
        """Return the side the evidence holds nearer by more than side_margin, else a tie."""
        if abs(self.value) > self.cfg.side_margin:
            return (-1 if self.value > 0 else 1), 'open'
        return (last_sign or -1), 'tie'

    def values(self):
        """Return the evidence at the turn's start."""
        return {'side_evidence': self.value}


class Memory(SideRule):
    """
    Away from the side seen nearer at the headings of the last ``keep_s``.

    Each half's nearness is kept at the heading it looked at
    (:class:`~.memory.HeadingMemory`), up to ``sector_deg`` off the heading of now, so
    a wall just turned away from, now out of view, still counts; where the memory has too
    little on either side, or the sides differ by no more than ``side_margin``,
    the policy's fall-back chooses (as ``away``).
    """

    name = 'memory'
    summary = 'away from the side seen nearer at the headings of the last seconds'
    params = (
        Param('keep_s', 4.0,
              "Adaptive, side rule memory: how long the image halves' nearness is kept by "
              'the heading they looked at (the yaw rate integrated on the capture stamps).',
              lo=0.1, hi=60.0, unit='s', old='memory_s'),
        Param('sector_deg', 90.0,
              'Adaptive, side rule memory: the turn goes away from the side whose headings, '
              'up to this far off the heading of now, were seen nearer (mean nearness, by '
              'more than adaptive.side_margin); else as away.',
              lo=1.0, hi=180.0, unit='deg', old='memory_sector_deg'),
    )
    space = {'keep_s': Range(1.0, 10.0), 'sector_deg': Range(30.0, 150.0)}

    def __init__(self, cfg, own):
        super().__init__(cfg, own)
        self.memory = HeadingMemory(own.keep_s)
        self.remembered = (math.nan, math.nan)

    def configure(self, cfg, own):
        """Take the config; the memory keeps what it holds, for its new horizon."""
        super().configure(cfg, own)
        self.memory.horizon = own.keep_s

    def reset(self):
        """Forget every heading seen."""
        self.memory.reset()

    def observe(self, image):
        """Keep the image's halves at the headings they looked at."""
        self.memory.add(image)

    def at_turn_start(self):
        """Read the memory's (left, right) nearness (1/s) once, for the side and the event."""
        self.remembered = self.memory.sides(0.0, math.radians(self.own.sector_deg))

    def choose(self, image, last_sign):
        """Return the side remembered nearer by more than side_margin, else None."""
        left, right = self.remembered
        if math.isfinite(left) and math.isfinite(right) and \
                abs(left - right) > self.cfg.side_margin:
            return (-1 if left > right else 1), 'memory'
        return None

    def values(self):
        """Return the memory's two sides at the turn's start."""
        return {'memory_left': self.remembered[0], 'memory_right': self.remembered[1]}


class Map(SideRule):
    """
    Towards open space on the nearness map around the MAV; the turn ends pointing into it.

    Every image's nearness profile goes into a polar map of the headings it looked along
    (:class:`~.polar_map.PolarMap`: what is in view overwrites, what is out of view is
    kept for ``keep_s`` with a falling confidence). At a turn's start each side's
    nearest free valley is found (VFH+: a run of known bins whose time-to-impact is above
    ``free_s``, ``valley_deg`` wide); the turn goes to the side of the nearer one,
    and on until the heading has turned that far, then while the view still fires. With no
    free valley known the side is the escape direction's (opposite the nearness vector
    sum, Bertrand, Lindemann & Egelhaaf 2015); in a dead end (both sides known near) the
    turn goes round, 180 deg, else it ends as the policy's turns do. A turn to a valley or
    round lasts at most ``turn_max_s``. Where the map knows nothing, the policy's
    fall-back chooses. ``moving``: the map holds what was seen where it was
    (:class:`~.polar_map.MovingMap`) instead of at its heading.
    """

    name = 'map'
    summary = 'towards open space on the nearness map around the MAV (the turn ends there)'
    needs_cues = frozenset({'flow_columns'})
    params = (
        Param('bin_deg', 5.0,
              'Adaptive, side rule map: the bins of the nearness map round the MAV.',
              lo=1.0, hi=90.0, unit='deg', old='map_bin_deg'),
        Param('keep_s', 6.0,
              'Adaptive, side rule map: how long a bin out of view is kept (its confidence '
              'falling to 0 over it).', lo=0.1, hi=60.0, unit='s', old='map_keep_s'),
        Param('free_s', 3.0,
              'Adaptive, side rule map: a bin whose time-to-impact is above this is free.',
              lo=0.1, hi=100.0, unit='s', old='map_free_s'),
        Param('valley_deg', 20.0,
              'Adaptive, side rule map: the narrowest run of free bins a turn ends pointing '
              'into.', lo=1.0, hi=180.0, unit='deg', old='map_valley_deg'),
        Param('turn_max_s', 6.0,
              'Adaptive, side rule map: the longest turn to a valley or round (in place of '
              'adaptive.turn_max_s).', lo=0.01, hi=10.0, unit='s', old='map_turn_max_s'),
        Param('moving', False,
              'Adaptive, side rule map: what was seen is held where it was and moves with '
              'the flight (dead reckoning in seconds of flight); false: each bin keeps its '
              'heading.', old='map_moving'),
    )
    space = {'bin_deg': Range(2.5, 15.0), 'keep_s': Range(1.0, 15.0),
             'free_s': Range(1.0, 6.0), 'valley_deg': Range(10.0, 60.0),
             'turn_max_s': Range(1.0, 8.0), 'moving': Range(choices=(False, True))}

    def __init__(self, cfg, own):
        super().__init__(cfg, own)
        self.map = self._new_map(own)
        self._turn()

    @staticmethod
    def _new_map(own):
        kind = MovingMap if own.moving else PolarMap
        return kind(own.bin_deg, own.keep_s)

    def _turn(self, escape=math.nan):
        self.escape, self.start, self.dead_end = escape, None, False
        self._limited = False          # the running turn goes to a valley or round
        self.valleys = {1: math.nan, -1: math.nan}     # the nearest free valley each side

    def configure(self, cfg, own):
        """Take the config; a new bin width starts a new map."""
        super().configure(cfg, own)
        if self.map.n != PolarMap.bins(own.bin_deg) or \
                isinstance(self.map, MovingMap) != bool(own.moving):
            self.map = self._new_map(own)
        self.map.keep_s = own.keep_s

    def reset(self):
        """Forget the map."""
        self.map.reset()
        self._turn()

    def observe(self, image):
        """Write the image's profile into the map."""
        self.map.add(image)

    def at_turn_start(self):
        """Read the escape direction and each side's free valley once, and the heading."""
        self._turn(self.map.escape())
        self.start = self.map.heading
        for sign in self.valleys:
            valley = self.map.free_valley(sign, 1.0 / self.own.free_s,
                                          self.own.valley_deg,
                                          start_deg=math.degrees(self.map.width))
            self.valleys[sign] = abs(valley)
        free = 1.0 / self.own.free_s
        self.dead_end = self.map.blocked(1, free) and self.map.blocked(-1, free)

    def choose(self, image, last_sign):
        """
        Return the side of the nearer free valley; with none, the escape direction's side.

        None when the map knows of neither (the policy's fall-back chooses).
        """
        left, right = self.valleys[1], self.valleys[-1]
        if math.isfinite(left) or math.isfinite(right):
            sign = 1 if not math.isfinite(right) or (math.isfinite(left) and left < right) \
                else -1
            return sign, 'map'
        if math.isfinite(self.escape) and abs(math.sin(self.escape)) > 1e-3:
            return (1 if self.escape > 0 else -1), 'map escape'
        return None

    def target_of(self, sign):
        """
        Return how far (rad) a turn to ``sign`` goes.

        To its free valley; round (pi) in a dead end (both sides known near); else NaN,
        the policy's own end.

        Parameters
        ----------
        sign : int
            The turn's side: -1 right, +1 left.

        Returns
        -------
        float
            How far the turn goes (rad), NaN for the policy's own end.

        """
        valley = self.valleys.get(sign, math.nan)
        if math.isfinite(valley):
            return valley
        return math.pi if self.dead_end else math.nan

    def goes_on(self, image, persists, sign):
        """Turn until the heading points into the free valley, then while the view fires."""
        target = self.target_of(sign) if self.start is not None else math.nan
        self._limited = math.isfinite(target)
        if not self._limited:
            return persists
        return (self.map.heading - self.start) * sign < target or persists

    def turn_limit(self, turn_max_s):
        """Return the rule's turn_max_s for a turn to a valley or round, else the policy's."""
        return self.own.turn_max_s if self._limited else turn_max_s

    def values(self):
        """Return the escape bearing and the free valleys at the turn's start (deg)."""
        return {'map_escape_deg': math.degrees(self.escape),
                'map_valley_left_deg': math.degrees(self.valleys[1]),
                'map_valley_right_deg': math.degrees(self.valleys[-1])}


SIDE_RULES = Registry('side rule')       # name -> SideRule class, in the order registered


def register_side_rule(rule):
    """
    Add a side rule class under its name (ValueError for a name that is taken).

    Parameters
    ----------
    rule : type
        A :class:`SideRule` subclass.

    Returns
    -------
    type
        The class.

    """
    return SIDE_RULES.add(rule.name, rule)


def unregister_side_rule(name):
    """
    Remove a side rule (a test's own); the shipped ones stay.

    Parameters
    ----------
    name : str
        The rule's name.

    """
    SIDE_RULES.remove(name)


for _rule in (SideRule, Right, Open, Memory, Map):
    register_side_rule(_rule)
SIDE_RULES.ship()


def summaries():
    """Return the ``side_rule`` parameter's text of the choices: 'name = summary; ...'."""
    return '; '.join(f'{name} = {rule.summary}' for name, rule in SIDE_RULES.items())
