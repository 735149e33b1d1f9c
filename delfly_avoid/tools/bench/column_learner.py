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
The flow teaching the appearance in flight: how soon a new room's columns are learned.

    python3 -m delfly_avoid.tools.bench.column_learner [--rooms generated:20000-20011]
        [--duration 60] [--seed 1]

The package's pilot flies each room (its controller, its turns); beside it, seeing the
same frames at 13 Hz, a :class:`~delfly_avoid.vision.column_learner.ColumnLearner` starts
from nothing in every room and learns each column's nearness from its texton histogram
(1000 samples a frame, five columns), taught by the flow's own columns only, never by
the truth. Each frame it predicts before it learns (prequential). Against the
simulator's truth (each column's depth over the speed), per time window of the flight:

* the median error of each column's nearness (1/s, capped at 4), the learner's beside
  the flow's own (the teacher);
* how well each ranks the columns that are near (true tau under 2 s) above the others
  (ROC AUC, scikit-learn): the learner's nearness, the flow's, and the column entropy
  (lower = nearer, the TMG threshold's cue per column);
* the share of frames the flow did not teach on (turning or too few vectors), and the
  learner's error on turning frames beside straight ones: the bias the MAV's own turns
  put in what it learns from.

Truth is read only here, to score; nothing of it reaches the learner or the pilot.
"""

import argparse
import math
import sys

import numpy as np

from ..cli import rooms as room_specs
from ...base.timing import RateGate
from ...sim.lockstep import CameraPilot, FlightConfig, fly
from ...sim.truth import true_columns
from ...vision.column_learner import ColumnLearner
from ...vision.texton_columns import column_entropies
from ...vision.textons import default_dictionary_path, TextonConfig, TextonDictionary
from ...vision.textons import TextonEntropy

WINDOWS = ((0, 10), (10, 20), (20, 40), (40, 60))
NEAR_S = 2.0                      # s: a column nearer than this is near


class LearningProbe(CameraPilot):
    """The package's pilot, and beside it a learner that sees its frames and its flow."""

    def __init__(self, cfg, rows):
        super().__init__(cfg)
        self.rows, self.probe_gate = rows, RateGate(TextonConfig.rate_hz)
        d = TextonDictionary.load(default_dictionary_path())
        self.engine = TextonEntropy(d, seed=cfg.seed + 1000)     # its own samples
        self.learner = ColumnLearner(d.n)
        self.last_est = None

    def estimate(self, world, t):
        """Return the optic flow's estimate of the newest frame, kept for the learner."""
        self.last_est = super().estimate(world, t)
        return self.last_est

    def step(self, world, t):
        """Fly the frame as the package does; then predict and learn on it."""
        out = super().step(world, t)
        est = self.last_est
        if self.probe_gate.due(t) and len(est.tau_columns):
            counts = self.engine.output(world.frame).column_counts
            s, v = world.vehicle.state, world.vehicle.config.speed
            truth = true_columns(world.room, s.x, s.y, s.yaw, v, len(counts))
            predicted, confidence = self.learner.predict(counts)
            taught = self.learner.targets(est.tau_columns, est.column_vectors, est.yaw_rate)
            flow = ColumnLearner(1).targets(est.tau_columns, est.column_vectors, 0.0)
            self.learner.learn(counts, est.tau_columns, est.column_vectors, est.yaw_rate)
            self.rows.append((t, predicted, confidence, flow, truth, column_entropies(counts),
                              taught, self.turning))
        return out


class Probe:
    """The (picklable) pilot factory: ``Probe(rows)(cfg)``."""

    def __init__(self, rows):
        self.rows = rows

    def __call__(self, cfg):
        """Return the probe pilot (:class:`LearningProbe`)."""
        return LearningProbe(cfg, self.rows)


def _auc(near, score):
    from sklearn.metrics import roc_auc_score
    ok = np.isfinite(score)
    if ok.sum() < 10 or len(set(near[ok])) < 2:
        return math.nan
    return float(roc_auc_score(near[ok], score[ok]))


def score(rows, lo, hi):
    """Return the figures of the rows whose t is in [lo, hi) s."""
    sel = [r for r in rows if lo <= r[0] < hi]
    if not sel:
        return None
    pred, flow, truth, ent = (np.concatenate([r[k] for r in sel]) for k in (1, 3, 4, 5))
    true_near = np.where(truth > 0, np.minimum(1.0 / np.maximum(truth, 1e-9), 4.0), 0.0)
    near = (truth > 0) & (truth < NEAR_S)
    taught = np.concatenate([np.isfinite(r[6]) for r in sel])
    turning = np.concatenate([np.full(len(r[1]), r[7]) for r in sel])
    err = np.abs(pred - true_near)
    return {'learned_err': float(np.nanmedian(err)),
            'flow_err': float(np.nanmedian(np.abs(flow - true_near))),
            'auc_learned': _auc(near, pred), 'auc_flow': _auc(near, flow),
            'auc_entropy': _auc(near, -ent), 'untaught': float(1 - taught.mean()),
            'err_turning': float(np.nanmedian(err[turning])) if turning.any() else math.nan,
            'err_straight': float(np.nanmedian(err[~turning])),
            'confidence': float(np.median([r[2] for r in sel]))}


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rooms', nargs='+', default=['generated:20000-20011'])
    ap.add_argument('--duration', type=float, default=60.0)
    ap.add_argument('--seed', type=int, default=1)
    args = ap.parse_args(argv)
    rooms = room_specs(args.rooms)
    per_room = []
    for name, spec in rooms.items():
        rows = []
        fly(FlightConfig(room=spec, duration=args.duration, seed=args.seed,
                         pilot=Probe(rows)))
        per_room.append([score(rows, lo, hi) for lo, hi in WINDOWS])
    print(f'{len(rooms)} rooms ({" ".join(args.rooms)}), seed {args.seed}, '
          f'{args.duration:g} s each; medians over the rooms')
    keys = ('learned_err', 'flow_err', 'auc_learned', 'auc_flow', 'auc_entropy', 'untaught',
            'err_straight', 'err_turning', 'confidence')
    print('| window (s) | ' + ' | '.join(keys) + ' |')
    print('|' + '---|' * (len(keys) + 1))
    out = []
    for k, (lo, hi) in enumerate(WINDOWS):
        got = [r[k] for r in per_room if r[k] is not None]
        if not got:
            continue
        med = {key: float(np.nanmedian([g[key] for g in got])) for key in keys}
        out.append(((lo, hi), med))
        print(f'| {lo}-{hi} | ' + ' | '.join(f'{med[key]:.3f}' for key in keys) + ' |')
    return out


if __name__ == '__main__':
    sys.exit(0 if main() else 1)
