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
evaluate_cues: the paper's evaluation (secs. 2.3 and 3.2) and threshold calibration.

    evaluate_cues --out DIR [sources ...] [--calibrate]

Sources (any mix; every result is given pooled and per source):
  --images DIR --fps F --contact-frame N   image folder, natural name order; frame i has
                                           a true time-to-contact of (N - i) / F (i: the
                                           number in the file name, else the position)
  --images DIR --labels CSV                per-frame t and ttc (columns t, ttc[, file])
  --video FILE ... --contact-time S | --contact-frame N
                                           a video approach (the paper's phone videos):
                                           t from the video's own timestamps, contact S s
                                           into it or at frame N (from 0); one value for
                                           every video, or one per video
  --bag BAG [--topic T] [--ttc-topic T]    images and true ttc from a rosbag2 bag
  --photos DIR|builtin [--points K]        sec. 2.2 zoom approaches into photographs
                                           (never past native resolution unless
                                           --past-native; builtin = bundled held-out photos)
  --sim ROOM ... --seeds S ... [--degradation D ...]   straight flights at the walls
  --frames CSV                             a frames.csv written before (no recomputation)

A contact before a sequence's last image is refused with the reason (its last frames would
get a negative time-to-contact). Writes into DIR: frames.csv (one row per frame: source,
sequence, frame, file, t, ttc_true, distance, the cues and shipped_fires: whether the
shipped controller's detection fires on the frame), slopes.csv, slopes.png
(fig. 4), distance.csv (TMG by distance to the wall, where frames have one: --sim, or a
distance column in --labels), auc.csv, roc.png (fig. 5) and prints tables like the
paper's tables 1-2. With --calibrate
it also picks tau_max, tau_sigma_max and entropy_threshold of (tau_OF and sigma_OF) or
TMG: the most true positives at a false-positive rate <= --max-fpr, at tau* =
--tau-star; it writes
calibrated_params.yaml (for --params-file: the thresholds of --policies, by default the
paper's and the default controller's) and a copy of the dictionary carrying the
calibration record (or, with --in-place, records it in --dictionary itself).
"""

import csv
import datetime
import json
import os
import sys

import numpy as np

from . import cli
from .. import evaluation as E
from .. import topics as T
from ..control import DEFAULT, POLICIES
from ..control.paper import LITERAL
from ..vision.images import ImageError
from ..vision.optic_flow import FlowConfig
from ..vision.textons import default_dictionary_path, DictionaryError, TextonDictionary


def _fraction(text):
    if '/' in text:
        a, b = text.split('/')
        return float(a) / float(b)
    return float(text)


# the policies whose configs carry the three calibrated thresholds
THRESHOLD_POLICIES = tuple(name for name, p in POLICIES.items()
                           if {'tau_max', 'tau_sigma_max', 'entropy_threshold'} <=
                           set(p.config.__dataclass_fields__))


def parser():
    """Return the argument parser."""
    ap = cli.ArgumentParser('evaluate_cues', description=__doc__)
    ap.add_argument('--out', required=True, help='output folder')
    ap.add_argument('--images', nargs='+', default=[], metavar='DIR')
    ap.add_argument('--fps', type=cli.positive_float, help='frame rate of --images')
    ap.add_argument('--contact-frame', type=float, nargs='+',
                    help='frame number of contact (--images, --video)')
    ap.add_argument('--video', nargs='+', default=[], metavar='FILE',
                    help='video approaches, labelled from their own timestamps')
    ap.add_argument('--contact-time', type=float, nargs='+',
                    help='seconds into each --video at which it reaches contact')
    ap.add_argument('--labels', help='CSV of t, ttc per frame of --images (one folder)')
    ap.add_argument('--bag', nargs='+', default=[])
    ap.add_argument('--topic', default=T.CAMERA)
    ap.add_argument('--ttc-topic', default=T.SIM_TIME_TO_IMPACT)
    ap.add_argument('--photos', nargs='+', default=[], metavar='DIR|builtin')
    ap.add_argument('--points', type=cli.positive_int, default=1, help='fixation points per photo')
    ap.add_argument('--past-native', action='store_true',
                    help="zoom 12.5x even past the photo's native resolution")
    ap.add_argument('--sim', nargs='+', default=[], metavar='ROOM')
    ap.add_argument('--seeds', nargs='+', type=cli.non_negative_int, default=[1])
    ap.add_argument('--degradation', nargs='+', type=cli.non_negative_float,
                    default=[0.5])
    ap.add_argument('--approaches', type=cli.positive_int, default=4, help='sim flights per seed')
    ap.add_argument('--start-distance', type=cli.positive_float, default=5.5,
                    help='m: the sim flights start this far from the wall ahead')
    ap.add_argument('--frames', nargs='+', default=[], metavar='CSV',
                    help='frames.csv files to evaluate instead of computing cues')
    ap.add_argument('--dictionary', default='', help='texton dictionary (default: packaged)')
    ap.add_argument('--samples', type=cli.non_negative_int, default=100, help='s of entropy_s100')
    ap.add_argument('--entropy', choices=('entropy_s100', 'entropy_all'),
                    default='entropy_s100', help='the TMG value the rules use')
    ap.add_argument('--calibrate', action='store_true')
    ap.add_argument('--tau-star', type=_fraction, default=4 / 3)
    ap.add_argument('--max-fpr', type=float, default=0.05)
    ap.add_argument('--fix', nargs='+', default=[], metavar='NAME=VALUE',
                    help='keep thresholds fixed while calibrating the others, e.g. '
                         'tau_max=2.0 tau_sigma_max=2.0')
    ap.add_argument('--policies', nargs='+', choices=THRESHOLD_POLICIES,
                    default=list(dict.fromkeys(('paper', DEFAULT))),
                    help='the policies whose thresholds calibrated_params.yaml sets '
                         '(default: paper and the default controller)')
    ap.add_argument('--in-place', action='store_true',
                    help='write the calibration record into --dictionary itself')
    ap.add_argument('--quiet', action='store_true', help='no progress bar')
    return ap


def sequences(opts):
    """Yield labelled sequences from every source named on the command line."""
    from ..sim import textures
    from ..sim.approach import fixation_points, photo_approach
    from ..sim.sequences import room_approaches
    if opts.images:
        if opts.labels:
            if len(opts.images) != 1:
                raise SystemExit('--labels goes with one --images folder')
            yield E.labelled_folder(opts.images[0], opts.labels)
        elif opts.fps is None or opts.contact_frame is None:
            raise SystemExit('--images needs --fps and --contact-frame, or --labels')
        else:
            for d, n in zip(opts.images, each(opts.contact_frame, opts.images,
                                              '--contact-frame')):
                yield E.images_folder(d, opts.fps, n)
    if opts.video:
        if (opts.contact_time is None) == (opts.contact_frame is None):
            raise SystemExit('--video needs --contact-time or --contact-frame (one of them)')
        given = opts.contact_time if opts.contact_time is not None else opts.contact_frame
        for path, value in zip(opts.video, each(given, opts.video, 'the contact')):
            if opts.contact_time is not None:
                yield E.video_sequence(path, contact_time=value)
            else:
                yield E.video_sequence(path, contact_frame=value)
    for bag in opts.bag:
        yield from E.bag_sequences(bag, opts.topic, opts.ttc_topic)
    for src in opts.photos:
        if src == 'builtin':
            photos = [(n, textures.bundled_photograph(n)) for n in textures.HELDOUT_PHOTOS]
            label = 'photos:builtin'
        else:
            photos = [(n, E.read_gray(os.path.join(src, n))) for n in E.image_files(src)]
            label = f'photos:{os.path.basename(os.path.normpath(src))}'
        for name, img in photos:
            for k, c in enumerate(fixation_points(img, opts.points, seed=k_seed(name))):
                frames, ttc, zoom = photo_approach(img, c, native=not opts.past_native)
                yield E.Sequence(label, f'{name}#{k}', frames, np.arange(len(frames)) / 30.0,
                                 ttc, {'zoom': round(float(zoom), 2),
                                       'photo_px': list(img.shape[::-1])})
    for room in opts.sim:
        for deg in opts.degradation:
            for seed in opts.seeds:
                yield from room_approaches(room, seed, opts.approaches, degradation=deg,
                                           start_distance=opts.start_distance)


def each(values, sources, option):
    """Return one value per source: a single value serves them all."""
    if len(values) == 1:
        return values * len(sources)
    if len(values) != len(sources):
        raise SystemExit(f'{option}: give one value, or one per source ({len(sources)}), '
                         f'not {len(values)}')
    return values


def k_seed(name):
    """Return a stable seed from a name (fixation points do not change between runs)."""
    return sum(ord(c) * (i + 1) for i, c in enumerate(name)) % (2 ** 31)


def compute(opts, dictionary):
    """Run the cores over every sequence; return the frame table and per-sequence info."""
    from tqdm import tqdm
    flow_cfg = FlowConfig()
    tables, info, bar = [], [], None
    for seq in sequences(opts):
        if bar is None:         # from the first sequence on: a bad source is one line
            bar = tqdm(desc='sequences', unit='seq', disable=opts.quiet, file=sys.stderr)
        tables.append(E.compute_cues(seq, dictionary, flow_cfg, opts.samples))
        info.append({'source': seq.source, 'sequence': seq.name, 'frames': len(seq.frames),
                     **seq.info})
        bar.update(1)
        bar.set_postfix(frames=sum(len(t['t']) for t in tables))
    if bar is not None:
        bar.close()
    return E.concat(tables), info


def select(table, source):
    """Return the rows of one source."""
    sel = np.asarray(table['source']) == source
    return {k: np.asarray(v)[sel] for k, v in table.items()}


def write_csv(path, rows, columns):
    """Write dict rows."""
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.DictWriter(f, columns, extrasaction='ignore')
        w.writeheader()
        for r in rows:
            w.writerow({k: (f'{v:.6g}' if isinstance(v, float) else v) for k, v in r.items()})


@cli.entry_point('evaluate_cues')
def main(argv=None):
    """Command-line entry point."""
    opts = parser().parse_args(argv)
    opts.argv = list(argv if argv is not None else sys.argv[1:])
    os.makedirs(opts.out, exist_ok=True)
    dict_path = opts.dictionary or default_dictionary_path()
    try:
        dictionary = TextonDictionary.load(dict_path)
    except DictionaryError as e:
        raise SystemExit(str(e))
    if opts.frames:
        table = E.concat([E.read_frames_csv(p) for p in opts.frames])
        info = []
    else:
        try:
            table, info = compute(opts, dictionary)
        except (OSError, ValueError, ImageError) as e:
            raise SystemExit(f'evaluate_cues: {e}')
        E.write_frames_csv(os.path.join(opts.out, 'frames.csv'), table)
    if not len(table['t']):
        raise SystemExit('evaluate_cues: no sequences: name at least one source')
    sources = list(dict.fromkeys(np.asarray(table['source']).tolist()))
    groups = [('all', table)] + ([(s, select(table, s)) for s in sources]
                                 if len(sources) > 1 else [])
    print(f'{len(table["t"])} frames in {len(set(table["sequence"]))} sequences from '
          f'{len(sources)} source(s); dictionary {dict_path}')
    # sec. 2.3
    slopes = []
    for name, tab in groups[1:] if len(groups) > 1 else groups:
        slopes += E.entropy_slopes(tab)
    for r in slopes:
        r.update(next((i for i in info if i['sequence'] == r['sequence']), {}))
    write_csv(os.path.join(opts.out, 'slopes.csv'), slopes,
              ['source', 'sequence', 'frames', 'slope', 'intercept', 'zoom', 'photo_px'])
    print('\nsec. 2.3, entropy (all positions) over time, one line per sequence:')
    for name, tab in groups:
        rows = E.entropy_slopes(tab)
        print(f'  {name:<28} {len(rows):>4} sequences, {100 * E.negative_share(rows):5.1f} % '
              'negative slopes (paper: 80 % phone videos, 90 % zoomed photos)')
    distance_table(opts, groups)
    zooms = [r['zoom'] for r in slopes if 'zoom' in r]
    if zooms:
        print(f'  zoom reached in the photo approaches: {min(zooms):.1f}x-{max(zooms):.1f}x '
              '(the paper: 12.5x, at native resolution)')
    # sec. 3.2
    auc_rows = []
    for name, tab in groups:
        for r in E.auc_table(tab, entropy=opts.entropy):
            auc_rows.append({'source': name, **r})
    write_csv(os.path.join(opts.out, 'auc.csv'), auc_rows,
              ['source', 'rule', 'tau_star', 'auc', 'auc_envelope', 'n_pos', 'n_neg'])
    for name, _tab in groups:
        rows = [r for r in auc_rows if r['source'] == name]
        print(f'\nsec. 3.2, AUC ({name}; TMG = {opts.entropy}; equal-quantile sweep):')
        print(E.format_auc_table(rows))
        print(f'AUC envelope over a threshold grid ({name}):')
        print(E.format_auc_table(rows, key='auc_envelope'))
    figures(opts, table, groups, slopes)
    if opts.calibrate:
        calibrate(opts, table, dictionary, dict_path, sources)
    return 0


def distance_table(opts, groups):
    """TMG by distance to the wall, with the shipped thresholds' firing shares."""
    names = {}                       # one column a value, named by the policies that hold it
    for name in opts.policies:
        value = float(POLICIES[name].config().entropy_threshold)
        names.setdefault(value, []).append(f'{name}.entropy_threshold')
    thresholds = {'/'.join(n): value for value, n in names.items()}
    rows = []
    for name, tab in groups:
        found = E.entropy_by_distance(tab, opts.entropy, thresholds=list(thresholds.values()))
        if not found:
            continue
        if not rows:
            print(f'\nTMG ({opts.entropy}) by distance to the wall ahead; % of frames below '
                  f'the shipped {", ".join(f"{k} ({v:.3g} bit)" for k, v in thresholds.items())}:')
        print(f'  {name}:')
        print('\n'.join('  ' + line for line in E.format_distance_table(
            found, list(thresholds.values())).splitlines()))
        rows += [{'source': name, 'lo': r['lo'], 'hi': r['hi'], 'frames': r['frames'],
                  'median': r['median'], 'p10': r['p10'], 'p90': r['p90'],
                  **{f'below_{k}': b for k, b in zip(thresholds, r['below'])}} for r in found]
    if rows:
        write_csv(os.path.join(opts.out, 'distance.csv'), rows, list(rows[0]))


def figures(opts, table, groups, slopes):
    """fig. 4 (entropy over time with linear fits) and fig. 5 (ROC curves at tau* 4/3)."""
    from .plot import plot_roc, plot_slopes
    p = plot_slopes(table, slopes, os.path.join(opts.out, 'slopes.png'))
    q = plot_roc(groups, opts.entropy, os.path.join(opts.out, 'roc.png'))
    print(f'\nfigures: {p}, {q}')


def calibrate(opts, table, dictionary, dict_path, sources):
    """Pick the thresholds, write the params file and the dictionary's record."""
    grids = E.default_grids(E.cue_values(table, opts.entropy))
    fixed = {}
    for item in opts.fix:
        name, _, value = item.partition('=')
        if name not in E.CALIBRATED:
            raise SystemExit(f'--fix: {name!r} is not one of {sorted(E.CALIBRATED)}')
        fixed[name] = float(value)
        grids[E.CALIBRATED[name]] = np.array([float(value)])
    cal = E.calibrate(table, opts.tau_star, opts.max_fpr, opts.entropy, grids=grids)
    aucs = {r['rule']: round(r['auc'], 4) for r in E.auc_table(
        table, tau_stars=[opts.tau_star], entropy=opts.entropy)}
    record = {
        'date': datetime.date.today().isoformat(),
        'command': 'evaluate_cues ' + ' '.join(opts.argv),
        'dictionary_sources': dictionary.made_by.get('sources', []),
        'data': sources, 'frames': int(len(table['t'])),
        'sequences': int(len(set(table['sequence']))),
        'rule': '(tau_OF and sigma_OF) or TMG', 'tmg': opts.entropy,
        'tau_star': opts.tau_star,
        'operating_point': {'max_fpr': opts.max_fpr, 'tpr': round(cal.tpr, 4),
                            'fpr': round(cal.fpr, 4), 'n_pos': cal.n_pos,
                            'n_neg': cal.n_neg},
        'thresholds': cal.thresholds(), 'fixed': fixed,
        'paper_thresholds': {k: LITERAL[k] for k in E.CALIBRATED},
        'auc': aucs,
    }
    comment = (f'evaluate_cues --calibrate, {record["date"]}: tau* = {opts.tau_star:.4g} s, '
               f'the most true positives at FPR <= {opts.max_fpr}\n'
               f'(TPR {cal.tpr:.3f}, FPR {cal.fpr:.3f}) on {record["frames"]} frames of '
               f'{", ".join(sources)}\ndictionary: {dict_path}; the paper\'s values: '
               f'{ {k: LITERAL[k] for k in E.CALIBRATED} }')
    params = os.path.join(opts.out, 'calibrated_params.yaml')
    with open(params, 'w', encoding='utf-8') as f:
        f.write(E.params_yaml(cal, comment, opts.policies))
    dictionary.calibration = record
    out = dict_path if opts.in_place else os.path.join(opts.out, 'textons_calibrated.json')
    dictionary.save(out)
    print(f'\ncalibrated at tau* = {opts.tau_star:.4g} s, FPR <= {opts.max_fpr}: '
          f'{json.dumps(cal.thresholds())} (TPR {cal.tpr:.3f}, FPR {cal.fpr:.3f}), for '
          f'{", ".join(opts.policies)}')
    print(f'  params file: {params}\n  dictionary with its calibration record: {out}')


if __name__ == '__main__':
    sys.exit(main())
