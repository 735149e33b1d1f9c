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
Recorded cue streams: deliveries of optic-flow and entropy cues and decision instants.

Seeded and deterministic: reordered and lost cues, gaps, jumps back in time, a clock
that lags or leads its images, images on texton_entropy's 13 Hz gate. test_policies.py
replays them through the controller and compares its decisions with the recorded fig. 6
decisions (test/data/paper_decisions.json), bit for bit.
"""

import hashlib
import json
import math
import random

from delfly_avoid.base.timing import RateGate

# the thresholds test/data/paper_decisions.json was recorded with (the record pins fig.
# 6's decisions on these, whatever thresholds the package ships)
RECORDED = {'tau_max': 2.216, 'entropy_threshold': 1.023}
CONFIGS = {
    'paper': {**RECORDED},
    'literal': {'tau_max': 2.0, 'entropy_threshold': 2.2},
    'lockstep': {**RECORDED, 'appearance_rate_hz': 13.0},
    'sequence': {**RECORDED, 'turn_commands': (-1.0, 0.4), 'turn_durations': (0.6, 0.3)},
}


def deliveries(seed=11, images=600):
    """Return [(kind, args)]: ('flow', [t, tau, sigma, yaw]), ('entropy', [t, h]), ('step', t)."""
    rng = random.Random(seed)
    gate, out, t = RateGate(13.0), [], 1.0
    for _ in range(images):
        t = round(t + (1 / 30 if rng.random() > 0.02 else 0.6), 6)     # some gaps
        if rng.random() < 0.005:
            t = round(t - 5.0, 6)                                       # a jump back
        tau = rng.choice([0.5, 1.5, 2.1, 3.0, -1.0, math.nan, 8.0])
        sigma = rng.choice([0.3, 1.0, 1.9, 3.0, math.nan])
        yaw = math.radians(rng.choice([0.0, 5.0, -11.0, 15.0, -30.0]))
        h = rng.choice([0.8, 1.1, 2.0, 3.5, math.nan]) if gate.due(t) else None
        parts = [('flow', [t, tau, sigma, yaw])]
        if h is not None:
            parts.append(('entropy', [t, h]))
        if rng.random() < 0.3:
            parts.reverse()
        for p in parts:
            if rng.random() < 0.05:
                continue                                                # lost
            out.append(p)
            out.append(('step', t + rng.choice([0.0, 0.0, 0.01, -0.01])))
        if rng.random() < 0.2:
            out.append(('step', t + 0.02))
    return out


def digest(obj):
    """Return the SHA-256 of an object's JSON (NaN as NaN, keys sorted)."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def replay(controller, stream):
    """Feed a stream to a controller; return its decisions and started-turn events."""
    decisions, events = [], []
    for kind, args in stream:
        if kind == 'flow':
            controller.update('flow', args[0], args[1:])
        elif kind == 'entropy':
            controller.update('appearance', args[0], args[1:])
        else:
            d = controller.step(args)
            decisions.append([d.command, d.state, d.stamp, d.blocked_by_gate, bool(d.note)])
            if d.event is not None:
                e = d.event.as_dict()
                e.pop('direction', None)      # the events before the split had no direction
                events.append(e)
    return decisions, events
