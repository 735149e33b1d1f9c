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
Fit the fused obstacle detector on simulated flights and write its file.

    ros2 run delfly_avoid train_detector --rooms generated:0-59 --out fused_detector.json

Flies every room with every seed (``--seeds``, default 1) and every cue selection of
``--cues`` (default: ``none``, straight flights into the walls, and ``both``, the default
controller's), in-process; each image gives the features of
:class:`delfly_avoid.control.detector.CueHistory` and a label from the simulator's truth:
a wall less than ``--horizon`` s ahead (1), more than ``--far`` s ahead (0), the images
between left out. A logistic regression (scikit-learn, balanced classes) is fitted on
them, and its threshold set where ``--false-alarm`` of the far images fire. The file
records the rooms, seeds and scores (``made_by``); with ``--validation ROOMS`` it is
scored on those too. Ctrl-C fits on the flights that finished (exit code 130). Fly it
with ``--set adaptive.learned.file=FILE``. Choose on the training range (generated seeds
0-9999), check on validation (10000-19999); the test range (20000-29999) is refused.
"""

import sys

import numpy as np

from . import cli
from ..control.decisions import Image
from ..control.detector import CueHistory, FEATURES, FusedDetector, standardise
from ..runs import FlightJob, fly_many
from ..sim import generator

IMAGE_KEYS = ('tau', 'tau_sigma', 'yaw_rate', 'entropy', 'tau_left', 'tau_right',
              'entropy_left', 'entropy_right')


def features_of_rows(rows):
    """
    Return the feature rows of a flight's per-frame rows (one image a frame).

    Parameters
    ----------
    rows : dict of ndarray
        A lock-step flight's rows (``t`` s and the cues of :data:`IMAGE_KEYS`).

    Returns
    -------
    ndarray, shape (n, len(FEATURES))
        What :class:`CueHistory` gives for each frame's image, in order.

    """
    history = CueHistory()
    columns = [np.asarray(rows[k], dtype=float) for k in IMAGE_KEYS]
    out = np.empty((len(rows['t']), len(FEATURES)))
    for k, stamp in enumerate(np.asarray(rows['t'], dtype=float)):
        values = {name: float(c[k]) for name, c in zip(IMAGE_KEYS, columns)}
        out[k] = history.add(Image(float(stamp), **values))
    return out


def labels(time_to_impact, horizon_s, far_s):
    """
    Return 1 (a wall < horizon_s ahead), 0 (> far_s ahead) or -1 (between: left out).

    ``time_to_impact`` (s) is the simulator's truth along the heading (inf: none ahead).
    """
    tti = np.asarray(time_to_impact, dtype=float)
    return np.where(tti < horizon_s, 1, np.where(tti > far_s, 0, -1))


def flight_data(job):
    """Fly one FlightJob in-process; return its features and time-to-impact."""
    from ..sim.lockstep import fly
    f = fly(job.config)
    return {'features': features_of_rows(f.rows).astype(np.float32),
            'tti': np.asarray(f.rows['tti_true'], dtype=np.float32)}


def collect(jobs, workers=2, desc='flights', groups=None):
    """
    Return (features, time-to-impact, stopped) of the jobs' images, in job order.

    ``stopped``: Ctrl-C ended it; the flights that finished are in the arrays.
    ``groups``: a label per job; then features and time-to-impact are dicts by label (every
    label a key, empty where none of its flights finished), all flown on one process pool.
    """
    results = [None] * len(jobs)

    def record(k, result):
        results[k] = result
    stopped = fly_many(flight_data, jobs, record, workers=workers, desc=desc)
    if groups is None:
        x, tti = _stack(results)
        return x, tti, stopped
    xs, ts = {}, {}
    for g in dict.fromkeys(groups):
        xs[g], ts[g] = _stack([r for r, h in zip(results, groups) if h == g])
    return xs, ts, stopped


def _stack(results):
    done = [r for r in results if r is not None]
    if not done:
        return np.empty((0, len(FEATURES))), np.empty(0)
    return (np.vstack([r['features'] for r in done]).astype(float),
            np.concatenate([r['tti'] for r in done]).astype(float))


def fit(features, y, false_alarm=0.05, c=1.0, made_by=None, horizon_s=2.0):
    """
    Fit the logistic model; return the FusedDetector.

    Parameters
    ----------
    features : ndarray, shape (n, len(FEATURES))
        Feature rows (NaN = missing: standardised to 0, the training mean).
    y : ndarray of int
        1 near, 0 far (rows with -1 are left out).
    false_alarm : float
        The fraction of the far rows at or above the threshold.
    c : float
        The inverse L2 regularisation strength (scikit-learn's ``C``).
    made_by : dict, optional
        Provenance to store in the file.
    horizon_s : float
        The horizon of the near label (s).

    """
    from sklearn.linear_model import LogisticRegression
    keep = y >= 0
    x, y = features[keep], y[keep]
    if len(np.unique(y)) < 2:
        raise ValueError(f'the flights gave {len(y)} labelled images of one label or none; '
                         'fly more rooms or longer')
    mean = np.nanmean(x, axis=0)
    mean = np.where(np.isfinite(mean), mean, 0.0)
    scale = np.nanstd(x, axis=0)
    scale = np.where(np.isfinite(scale) & (scale > 1e-9), scale, 1.0)
    z = standardise(x, mean, scale)
    model = LogisticRegression(C=c, class_weight='balanced', max_iter=5000).fit(z, y)
    det = FusedDetector(tuple(model.coef_[0]), float(model.intercept_[0]), tuple(mean),
                        tuple(scale), 0.5, horizon_s)
    p = det.probability(x)
    threshold = float(np.clip(np.quantile(p[y == 0], 1.0 - false_alarm), 1e-3, 0.999))
    return FusedDetector(det.weights, det.bias, det.mean, det.scale, threshold, horizon_s,
                         dict(made_by or {}))


def scores(det, features, y):
    """Return the AUC, the near images' hit rate and the far images' false-alarm rate."""
    from sklearn.metrics import roc_auc_score
    keep = y >= 0
    p, y = det.probability(features[keep]), y[keep]
    fired = p >= det.threshold
    return {'images': int(len(y)), 'near': int(y.sum()),
            'auc': round(float(roc_auc_score(y, p)), 4) if len(np.unique(y)) > 1 else None,
            'hit_rate': round(float(fired[y == 1].mean()), 4) if y.any() else None,
            'false_alarm_rate': round(float(fired[y == 0].mean()), 4)
            if (y == 0).any() else None}


def parser():
    """Return the argument parser."""
    ap = cli.ArgumentParser('train_detector', description=__doc__)
    ap.add_argument('--rooms', nargs='+', required=True,
                    help='training rooms: names, room files, generated:[FAMILY:]SEEDS')
    ap.add_argument('--seeds', type=cli.seeds, default=cli.seeds('1'),
                    help='flight seeds per room (a count N = 1..N, a range, a list)')
    ap.add_argument('--cues', nargs='+', default=['none', 'both'],
                    choices=('none', 'both', 'optic_flow', 'appearance'),
                    help='who flies: none = straight into the walls, both = the default '
                         'controller')
    ap.add_argument('--validation', nargs='+', default=[],
                    help='rooms to score the fitted detector on (seed 1, the same cues)')
    ap.add_argument('--duration', type=cli.positive_float, default=60.0, help='s a flight')
    ap.add_argument('--horizon', type=cli.positive_float, default=2.0,
                    help='s: a wall nearer than this ahead is the near label')
    ap.add_argument('--far', type=cli.positive_float, default=4.0,
                    help='s: one farther than this is the far label')
    ap.add_argument('--false-alarm', type=cli.positive_float, default=0.05,
                    help='the fraction of far training images that fire at the threshold')
    ap.add_argument('--jobs', type=cli.positive_int, default=2, help='worker processes')
    ap.add_argument('--out', required=True, help='the detector file to write')
    return ap


def _jobs(rooms, seeds, cues, duration):
    return [FlightJob(spec, seed, duration, cues=c) for spec in rooms.values()
            for seed in seeds for c in cues]


def _refuse_test_range(rooms, option):
    for spec in rooms.values():
        if generator.in_test_range(spec):
            raise cli.UsageError(f'{option}: {spec} is in the test range (seeds '
                                 f'{generator.SPLITS["test"][0]}-{generator.SPLITS["test"][1]})'
                                 ', which no choice is made on')


@cli.entry_point('train_detector')
def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    if not args.far >= args.horizon:
        raise cli.UsageError('--far must be at least --horizon')
    if not 0 < args.false_alarm < 1:
        raise cli.UsageError('--false-alarm must lie in (0, 1)')
    train, valid = cli.rooms(args.rooms), cli.rooms(args.validation)
    _refuse_test_range(train, '--rooms')
    _refuse_test_range(valid, '--validation')
    # every flight before the fit, training and validation on one pool: a worker forked
    # after scikit-learn's fit (its BLAS and OpenMP threads), or from a process whose
    # earlier pool and progress bar left threads behind, can hang
    jobs = _jobs(train, args.seeds, args.cues, args.duration)
    groups = ['training'] * len(jobs)
    if valid:
        more = _jobs(valid, [1], args.cues, args.duration)
        jobs, groups = jobs + more, groups + ['validation'] * len(more)
    xs, ts, stopped = collect(jobs, args.jobs, 'flights', groups)
    x, tti = xs['training'], ts['training']
    xv, tv = xs.get('validation'), ts.get('validation')
    y = labels(tti, args.horizon, args.far)
    made_by = {'tool': 'train_detector', 'rooms': args.rooms,
               'seeds': cli.seed_range(args.seeds), 'cues': args.cues,
               'duration_s': args.duration, 'far_s': args.far,
               'false_alarm': args.false_alarm}
    if stopped:                  # Ctrl-C: fit on the flights that finished, and say so
        if not len(y):
            print('train_detector: interrupted before a flight finished', file=sys.stderr)
            return 130
        made_by['stopped_after_images'] = int(len(y))
    try:
        det = fit(x, y, args.false_alarm, made_by=made_by, horizon_s=args.horizon)
    except ValueError as e:
        raise cli.UsageError(str(e)) from None
    made_by = det.made_by                   # (the file's own copy, filled in below)
    made_by['training'] = scores(det, x, y)
    if tv is not None and len(tv):
        made_by['validation_rooms'] = args.validation
        made_by['validation'] = scores(det, xv, labels(tv, args.horizon, args.far))
    det.save(args.out)
    print(f'{args.out}: threshold {det.threshold:.3f}; ' + '; '.join(
        f'{k} ' + ', '.join(f'{n} {v}' for n, v in made_by[k].items())
        for k in ('training', 'validation') if k in made_by))
    return 130 if stopped else 0


if __name__ == '__main__':
    sys.exit(main())
