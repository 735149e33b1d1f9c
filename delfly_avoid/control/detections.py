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
The adaptive policy's extra detections, as plug-ins: what fires beside fig. 6's rule.

A detection is a class registered under its name in :data:`DETECTIONS`, the name it fires
as (an event's ``cues``). Like a side rule (:mod:`.sides`) it owns its state and its
parameters: its rows (``params``, local names) appear under its name in the policy's
namespace (``adaptive.<detection>.<parameter>``), its ``space`` in the tuner's, and its
values reach it as ``self.own``. The policy asks it, image by image:

* :meth:`Detection.observe`: once for every image the policy decides on;
* :meth:`Detection.fires`: whether it fires on that image, under the detection rule or
  the looser clear rule of a running turn (:class:`~.rules.Rule`: which cues are on);
* :meth:`Detection.values`: what a turn's event reports of it;
* :meth:`Detection.reset`: stale inputs, time running backwards.

Each one is off at its parameters' zero (or ''). The shipped ones, in the order they fire:
``learned`` (a fused detector's file, :mod:`.detector`), ``half`` (the nearer image
half's optic flow), ``flow_lost`` (no optic-flow estimate for a while) and
``half_appearance`` (one image half plain). A new one is one class and one
:func:`register_detection` line. No rclpy.
"""

import math

from .detector import CueHistory, DetectorError, load_cached
from .halves import nearer_half, plain_half
from .policy import HALF_CUES, Range, TIME_EPS
from ..base.plugins import Registry
from ..base.spec import Param


class Detection:
    """The protocol: a detection that never fires (subclasses say when they do)."""

    name = ''
    summary = ''
    params = ()               # its own rows (Param, local names), under adaptive.<name>.
    space = {}                # the tuner's ranges of its own parameters ({name: Range})

    def __init__(self, cfg, own):
        self.configure(cfg, own)

    def configure(self, cfg, own):
        """
        Take the policy's (new) config and the detection's own values.

        Parameters
        ----------
        cfg : AdaptiveConfig
            The policy's config.
        own : types.SimpleNamespace
            The detection's own values, by its rows' names.

        """
        self.cfg, self.own = cfg, own

    @staticmethod
    def check(own):
        """
        Return None when the detection's own values are consistent, else the reason.

        Parameters
        ----------
        own : types.SimpleNamespace
            The detection's own values.

        Returns
        -------
        str or None
            The reason they cannot be used.

        """
        return None

    def needs(self):
        """Return the cues of the table it waits for as it is set (the image halves ...)."""
        return frozenset()

    def observe(self, image):
        """
        See one image the policy decides on (once an image).

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        """

    def fires(self, rule, image):
        """
        Return whether it fires on ``image`` under ``rule`` (the cues that are on).

        Parameters
        ----------
        rule : Rule
            The detection rule, or a running turn's clear rule (which cues are on).
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        Returns
        -------
        bool
            Whether it fires.

        """
        return False

    def values(self):
        """Return what a turn's event reports of it (name -> value)."""
        return {}

    def reset(self):
        """Forget what was seen."""


class Learned(Detection):
    """A fused detector's probability of a wall within its horizon (``train_detector``)."""

    name = 'learned'
    summary = "a fused detector's probability of a wall within its horizon"
    params = (
        Param('file', '',
              "Adaptive: a fused detector's file (train_detector; 'default' = the packaged "
              'one): detection also when its probability of a wall within its horizon is at '
              "least adaptive.learned.threshold; '' = off.", max_len=4096, old='detector_file'),
        Param('threshold', 0.0,
              "Adaptive: the fused detector's probability threshold; 0 = the file's own.",
              lo=0.0, hi=0.999, old='detector_threshold'),
    )

    def __init__(self, cfg, own):
        self.history = CueHistory()    # the fused detector's features ...
        self.probability = math.nan    # ... and its probability for the newest image
        self.fired = False
        super().__init__(cfg, own)

    def configure(self, cfg, own):
        """Take the values; load the detector's file (once while it stands)."""
        super().configure(cfg, own)
        self.detector = load_cached(own.file) if own.file else None

    @staticmethod
    def check(own):
        """Return the reason a detector's file cannot be used, else None."""
        if own.file:
            try:
                load_cached(own.file)
            except DetectorError as e:
                return f'adaptive.learned.file: {e}'
        return None

    def needs(self):
        """Return the image halves when a detector is loaded (they are among its features)."""
        return frozenset(HALF_CUES) if self.own.file else frozenset()

    def observe(self, image):
        """Add the image to the detector's features and take its probability."""
        if self.detector is None:
            self.fired = False
            return
        self.probability = float(self.detector.probability(self.history.add(image)))
        self.fired = self.probability >= self.detector.threshold_of(self.own.threshold)

    def fires(self, rule, image):
        """Return whether the detector fired on the image (whatever the cues in use)."""
        return self.fired

    def values(self):
        """Return the probability of the newest image, when a detector is loaded."""
        return {} if self.detector is None else {'probability': self.probability}

    def reset(self):
        """Forget the features."""
        self.history.reset()


class NearHalf(Detection):
    """The nearer image half's optic-flow time-to-impact below a bound (a wall beside)."""

    name = 'half'
    summary = "the nearer image half's optic-flow time-to-impact"
    params = (
        Param('tau_max', 1.19,
              "Adaptive: detection also when the nearer image half's time-to-impact is below "
              'this (a wall beside the path); 0 = off.', lo=0.0, hi=100.0, unit='s',
              old='half_tau_max'),
    )
    space = {'tau_max': Range(0.0, 2.5)}

    def needs(self):
        """Return the image halves when it is on."""
        return frozenset(HALF_CUES) if self.own.tau_max > 0 else frozenset()

    def fires(self, rule, image):
        """Return whether the nearer half is nearer than tau_max (optic flow on)."""
        return rule.use_optic_flow and nearer_half(image) < self.own.tau_max


class FlowLost(Detection):
    """
    No optic-flow estimate for ``after_s`` (capture stamps).

    A textureless surface filling the view leaves the corner detector too few features
    to track.
    """

    name = 'flow_lost'
    summary = 'no optic-flow estimate for a while'
    params = (
        Param('after_s', 0.133,
              'Adaptive: detection also when the optic flow has given no estimate (too few '
              'features tracked: a textureless surface filling the view) for this long, on '
              "the images' capture stamps; 0 = off.", lo=0.0, hi=10.0, unit='s',
              old='flow_lost_s'),
    )
    space = {'after_s': Range(0.0, 0.5)}

    def __init__(self, cfg, own):
        self.lost_since = None         # stamp of the first of the images without optic flow
        self.lost_for = 0.0
        super().__init__(cfg, own)

    def observe(self, image):
        """
        Take for how long (s, capture stamps) the optic flow has had no estimate.

        0 while the newest image has a tau_OF; else the time from the first image of the
        run without one to this image.
        """
        if math.isfinite(image.tau):
            self.lost_since, self.lost_for = None, 0.0
            return
        if self.lost_since is None:                # (reset() forgets it on a jump back)
            self.lost_since = image.stamp
        self.lost_for = image.stamp - self.lost_since

    def fires(self, rule, image):
        """Return whether the flow has been lost for after_s at least (optic flow on)."""
        return rule.use_optic_flow and self.own.after_s > 0 and \
            self.lost_for >= self.own.after_s - TIME_EPS

    def reset(self):
        """Forget the run of images without optic flow."""
        self.lost_since = None


class PlainHalf(Detection):
    """One image half plainer than ``entropy_threshold`` and than the other by a margin."""

    name = 'half_appearance'
    summary = 'one image half plain (TMG), the other not'
    params = (
        Param('entropy_threshold', 0.0,
              'Adaptive: detection also when the TMG entropy of an image half '
              "(appearance/halves) is below this and below the other half's by "
              'adaptive.side_entropy_margin (a plain surface close up on one side); 0 = off.',
              lo=0.0, hi=32.0, unit='bit', old='half_entropy_threshold'),
    )
    space = {'entropy_threshold': Range(0.0, 3.0)}

    def needs(self):
        """Return the image halves when it is on."""
        return frozenset(HALF_CUES) if self.own.entropy_threshold > 0 else frozenset()

    def fires(self, rule, image):
        """Return whether a half is plain and the other not (appearance on)."""
        return rule.use_appearance and \
            plain_half(image, self.cfg.side_entropy_margin) < self.own.entropy_threshold


DETECTIONS = Registry('detection')      # name -> Detection class, in the order they fire


def register_detection(detection):
    """
    Add a detection class under its name (ValueError for a name that is taken).

    Parameters
    ----------
    detection : type
        A :class:`Detection` subclass.

    Returns
    -------
    type
        The class.

    """
    return DETECTIONS.add(detection.name, detection)


def unregister_detection(name):
    """
    Remove a detection (a test's own); the shipped ones stay.

    Parameters
    ----------
    name : str
        The detection's name.

    """
    DETECTIONS.remove(name)


for _detection in (Learned, NearHalf, FlowLost, PlainHalf):
    register_detection(_detection)
DETECTIONS.ship()
