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
The cue table: every cue the ground station computes, once, as data.

A row (:class:`Cue`) says what the cue is: its name, its topic and message type, the
fields of the message and the cue values they carry, whether it is one value per image,
per image half or per column (:data:`PER`), which node computes it from which source
(:data:`SOURCES`), and how the synchroniser matches it to the image it decides
(:data:`SYNC`). Its ``compute`` is the core function: from what the source's core gave for
one frame (:class:`FlowOutput`, :class:`AppearanceOutput`) to the values of the message's
fields, or None when the frame gives no message of it.

Both engines go through the table: the optic_flow and texton_entropy nodes publish each
cue of their source with its ``compute`` (one nobody subscribes to is not computed) and
the rudder_controller subscribes to the rows its policy reads; the in-process engine
(``sim/lockstep.py``) hands the same ``compute``'s values to the same
:meth:`RudderController.update <delfly_avoid.control.RudderController.update>`.
A new cue is a core function and one row (:func:`register`); ``topics.py`` takes the
cue topics' names and types from the rows, and docs/nodes.md's topic tables and every
node's ``--help`` are generated from them. No rclpy, no other module of the package.
"""

from collections import namedtuple
from dataclasses import dataclass
import math

import numpy as np

from .vision.lens import column_bearings, FOV_HORIZONTAL_DEG
from .vision.texton_columns import column_entropies

# how many values a cue has per image
IMAGE, HALF, COLUMN = 'image', 'half', 'column'
PER = (IMAGE, HALF, COLUMN)
# what a cue is computed from: the node that computes it, the frames it sees
SOURCES = {'optic_flow': 'optic_flow', 'appearance': 'texton_entropy'}
# how the synchroniser (control/sync.py) matches a cue to the image it decides:
# DECIDED: the image decided (one per camera frame, the newest is due);
# SAMPLED: the newest one stamped at most input_timeout before the image decided (a cue at
#   a lower rate; with appearance_rate_hz > 0 an image it is due on waits for it);
# 'with:NAME': computed from the same frame as cue NAME, matched by that frame's stamp;
#   awaited when the policy needs it (Policy.needs).
DECIDED, SAMPLED = 'decided', 'sampled'
SYNC = (DECIDED, SAMPLED, 'with:<cue>')

V3S = 'geometry_msgs/msg/Vector3Stamped'
SCAN = 'sensor_msgs/msg/LaserScan'

# what a source's core gives for one frame, as both engines hand it to ``compute``:
# the frame (gray, as the core saw it), the optic-flow estimate, the image width (px) and
# the horizontal field of view (deg)
FlowOutput = namedtuple('FlowOutput', 'frame estimate width fov_horizontal_deg',
                        defaults=(FOV_HORIZONTAL_DEG,))
# the frame, its TMG (bit), its halves' ((left, right) bit, or None), the samples drawn
# for the whole (0 = every position) and for each half, log2 of the textons, the TMG's
# samples' texton counts per column (columns x textons, 0 = the left one; or None) and the
# field of view (deg) the columns divide
AppearanceOutput = namedtuple(
    'AppearanceOutput', 'frame entropy halves samples half_samples max_entropy '
    'column_counts fov_horizontal_deg', defaults=(None, FOV_HORIZONTAL_DEG))


@dataclass(frozen=True)
class Field:
    """One field of a cue's message: its path, the cue value it carries ('' = none), what."""

    path: str              # 'vector.x', 'ranges' ...
    value: str             # the value's name in an Image ('' = context, read by nobody)
    meaning: str           # what it holds, with its unit


@dataclass(frozen=True)
class Cue:
    """One row of the cue table."""

    name: str              # the cue's name: what Policy.needs names
    topic: str             # relative topic name
    message: str           # its type, 'pkg/msg/Name': a common_interfaces message
    per: str               # IMAGE, HALF or COLUMN
    source: str            # a key of SOURCES: which core's output ``compute`` reads
    sync: str              # DECIDED, SAMPLED or 'with:NAME'
    fields: tuple          # Field rows, in the message's order
    compute: object        # compute(output) -> the fields' values in order, or None
    doc: str               # when a message goes out

    @property
    def node(self):
        """Return the node that computes and publishes the cue."""
        return SOURCES[self.source]

    @property
    def values(self):
        """Return the names of the cue values its message carries, in order."""
        return tuple(f.value for f in self.fields if f.value)

    @property
    def partner(self):
        """Return the cue whose frame this one is matched by ('with:NAME'), else ''."""
        return self.sync[5:] if self.sync.startswith('with:') else ''

    def pick(self, fields):
        """
        Return the cue values of a message's field values (all fields, in order).

        Parameters
        ----------
        fields : sequence of float
            A message's field values, in the message's order.

        Returns
        -------
        tuple of float
            The cue's values.

        """
        return tuple(v for f, v in zip(self.fields, fields) if f.value)

    def fields_text(self):
        """Return the meaning of the message's fields as one line."""
        return '; '.join(f'{f.path} = {f.meaning}' for f in self.fields)


def _flow(out):
    e = out.estimate
    return e.tau, e.tau_sigma, e.yaw_rate


def _flow_halves(out):
    e, half = out.estimate, out.width / 2
    return e.tau_left, e.tau_right, (e.foe[0] - half) / half


def _scan(ranges, intensities, fov_horizontal_deg):
    """Return a column cue's LaserScan fields from its left-to-right values per column."""
    bearings = column_bearings(len(ranges), fov_horizontal_deg)
    step = float(bearings[1] - bearings[0]) if len(ranges) > 1 else 0.0
    # right to left, as a LaserScan runs counter-clockwise from angle_min
    return (np.asarray(ranges)[::-1], np.asarray(intensities)[::-1].astype(float),
            float(bearings[0]), float(bearings[-1]), step)


def _flow_columns(out):
    e = out.estimate
    if len(e.tau_columns) == 0:                  # no estimate: no profile this frame
        return None
    return _scan(e.tau_columns, e.column_vectors, out.fov_horizontal_deg)


def _appearance(out):
    return out.entropy, out.samples, out.max_entropy


def _appearance_halves(out):
    return None if out.halves is None else (*out.halves, out.half_samples)


def _appearance_columns(out):
    if out.column_counts is None:
        return None
    counts = np.asarray(out.column_counts)
    return _scan(column_entropies(counts), counts.sum(axis=1), out.fov_horizontal_deg)


# the bearing fields of a column cue's LaserScan
SCAN_ANGLES = (
    Field('angle_min', '', "the right column's bearing (rad, REP 103: + = left)"),
    Field('angle_max', '', "the left column's bearing (rad)"),
    Field('angle_increment', '', 'between neighbouring columns (rad): the columns are '
          'equal sectors of the field of view (lens.column_bearings)'))


TAU_HALF = 'time-to-impact of the {} image half (s; negative = receding, NaN = too few '\
           'vectors there)'
# the rows, in the order each node publishes them (a frame's halves just before its
# whole-image message: a controller that waits for the halves has them in time)
TABLE = {}


def register(cue):
    """
    Add a row to the cue table (a toy cue in a test, a new cue of a module); return it.

    Parameters
    ----------
    cue : Cue
        The row.

    Returns
    -------
    Cue
        ``cue``.

    """
    if cue.per not in PER:
        raise ValueError(f'cue {cue.name!r}: per must be one of {PER}, not {cue.per!r}')
    if cue.source not in SOURCES:
        raise ValueError(f'cue {cue.name!r}: source must be one of {list(SOURCES)}')
    if cue.sync not in (DECIDED, SAMPLED) and cue.partner not in TABLE:
        raise ValueError(f'cue {cue.name!r}: sync must be {DECIDED!r}, {SAMPLED!r} or '
                         f"'with:NAME' of a cue in the table, not {cue.sync!r}")
    taken = {v for c in TABLE.values() if c.name != cue.name for v in c.values}
    if taken & set(cue.values):
        raise ValueError(f'cue {cue.name!r}: values {sorted(taken & set(cue.values))} '
                         'belong to another cue')
    TABLE[cue.name] = cue
    return cue


def unregister(name):
    """
    Remove a row added with :func:`register` (a test's toy cue).

    Parameters
    ----------
    name : str
        The row's name.

    """
    TABLE.pop(name, None)


def of_source(source):
    """
    Return the rows computed from ``source`` ('optic_flow' or 'appearance'), in order.

    Parameters
    ----------
    source : str
        'optic_flow' or 'appearance'.

    Returns
    -------
    list of Cue
        The rows.

    """
    return [c for c in TABLE.values() if c.source == source]


def value_names():
    """Return the name of every cue value in the table, in the table's order."""
    return tuple(v for c in TABLE.values() for v in c.values)


FLOW = register(Cue(
    'flow', 'optic_flow/cues', V3S, IMAGE, 'optic_flow', DECIDED,
    (Field('vector.x', 'tau', 'tau_OF, the median time-to-impact (s; negative = receding)'),
     Field('vector.y', 'tau_sigma', "sigma_OF, the standard deviation of the vectors' tau "
           '(s)'),
     Field('vector.z', 'yaw_rate', 'the yaw rate (rad/s, REP 103: + = left)')),
    _flow, "one per frame, header = the frame's (stamp, frame_id); NaN = no estimate"))
FLOW_HALVES = register(Cue(
    'flow_halves', 'optic_flow/halves', V3S, HALF, 'optic_flow', 'with:flow',
    (Field('vector.x', 'tau_left', TAU_HALF.format('left')),
     Field('vector.y', 'tau_right', TAU_HALF.format('right')),
     Field('vector.z', '', 'column of the Focus of Expansion, -1 (left edge) .. +1 (right '
           'edge); NaN = none')),
    _flow_halves, 'one per frame, just before its optic_flow/cues, same header'))
FLOW_COLUMNS = register(Cue(
    'flow_columns', 'optic_flow/columns', SCAN, COLUMN, 'optic_flow', 'with:flow',
    (Field('ranges', 'tau_columns', "each column's time-to-impact from the translational "
           'flow (s; negative = receding, NaN = too few vectors), from the right column '
           'to the left'),
     Field('intensities', 'column_vectors', "each column's flow vectors"), *SCAN_ANGLES),
    _flow_columns, 'one per frame with an estimate, just before its optic_flow/cues, same '
    'header; profile_columns columns'))
APPEARANCE = register(Cue(
    'appearance', 'appearance/cues', V3S, IMAGE, 'appearance', SAMPLED,
    (Field('vector.x', 'entropy', 'TMG, the texton-histogram entropy (bit)'),
     Field('vector.y', '', 'samples drawn (0 = every position)'),
     Field('vector.z', '', 'log2(textons), the largest entropy the dictionary allows '
           '(bit)')),
    _appearance, "one per processed frame (rate_hz), header = the frame's (stamp, "
    'frame_id)'))
APPEARANCE_HALVES = register(Cue(
    'appearance_halves', 'appearance/halves', V3S, HALF, 'appearance', 'with:appearance',
    (Field('vector.x', 'entropy_left', 'TMG of the left image half (bit)'),
     Field('vector.y', 'entropy_right', 'TMG of the right image half (bit)'),
     Field('vector.z', '', 'samples per half')),
    _appearance_halves, 'one per processed frame with half_samples > 0, just before its '
    'appearance/cues, same header'))
APPEARANCE_COLUMNS = register(Cue(
    'appearance_columns', 'appearance/columns', SCAN, COLUMN, 'appearance', 'with:appearance',
    (Field('ranges', 'entropy_columns', "each column's TMG: the entropy (bit) of the "
           'column samples whose centre lies in it, NaN for none, from the right column '
           "to the left (the optic flow's columns)"),
     Field('intensities', 'appearance_column_samples', 'the samples in each column'),
     *SCAN_ANGLES),
    _appearance_columns, 'one per processed frame with profile_columns > 0, just before '
    'its appearance/cues, same header'))


def nearness(tau):
    """
    Return a time-to-impact's nearness, 1 / tau (1/s).

    Parameters
    ----------
    tau : float
        Time-to-impact (s; negative = receding, NaN = unknown).

    Returns
    -------
    float
        1 / tau (1/s) while approaching, 0 receding, NaN unknown.

    """
    if math.isnan(tau):
        return math.nan
    return 1.0 / tau if tau > 0 else 0.0


def publish_order(source):
    """
    Return a source's rows in the order a frame's messages go out: partners last.

    Parameters
    ----------
    source : str
        'optic_flow' or 'appearance'.

    Returns
    -------
    list of Cue
        The rows.

    """
    rows = of_source(source)
    return [c for c in rows if c.partner] + [c for c in rows if not c.partner]


def nan_values(cue):
    """
    Return the values of a cue that has not come: NaN for each.

    Parameters
    ----------
    cue : Cue
        The row.

    Returns
    -------
    tuple of float
        NaN, once per value.

    """
    return (math.nan,) * len(cue.values)


def feed(controller, stamp, source, output):
    """
    Hand a controller every cue a source's output gives, in the order the node sends them.

    The in-process engine's path (``sim/lockstep.py``); the nodes' is the same ``compute``
    encoded into the row's message and read back (``nodes/messages.py``).

    Parameters
    ----------
    controller : delfly_avoid.control.RudderController
        Anything with ``update(name, stamp, values)``.
    stamp : float
        The frame's capture stamp (s).
    source : str
        A key of SOURCES.
    output : FlowOutput or AppearanceOutput
        What the source's core gave for the frame.

    """
    for cue in publish_order(source):
        fields = cue.compute(output)
        if fields is not None:
            controller.update(cue.name, stamp, cue.pick(fields))
