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
The paper's statistics: the entropy slopes of sec. 2.3 and the ROC / AUC of sec. 3.2.

:func:`entropy_slopes` fits one least-squares line per sequence; :func:`roc` and
:func:`auc_table` give the paper's five rules at the six tau*; the sweep of a rule with
several thresholds is described in :mod:`delfly_avoid.evaluation`. No rclpy.
"""

import math

import numpy as np

TAU_STARS = (1 / 3, 2 / 3, 1.0, 4 / 3, 5 / 3, 2.0)
TAU_STAR_NAMES = {1 / 3: '1/3', 2 / 3: '2/3', 1.0: '1', 4 / 3: '4/3', 5 / 3: '5/3', 2.0: '2'}
# the paper's five rules, in the order of its tables
RULES = ('tau', 'tmg', 'tau_and_sigma', 'tau_or_tmg', 'tau_and_sigma_or_tmg')
RULE_LABELS = {'tau': 'tau_OF', 'tmg': 'TMG', 'tau_and_sigma': 'tau_OF and sigma_OF',
               'tau_or_tmg': 'tau_OF or TMG',
               'tau_and_sigma_or_tmg': '(tau_OF and sigma_OF) or TMG'}
RULE_SHORT = {'tau': 'tau', 'tmg': 'TMG', 'tau_and_sigma': 'tau&sigma',
              'tau_or_tmg': 'tau|TMG', 'tau_and_sigma_or_tmg': '(tau&sigma)|TMG'}
# the cues each rule thresholds
RULE_CUES = {'tau': ('tau',), 'tmg': ('tmg',), 'tau_and_sigma': ('tau', 'sigma'),
             'tau_or_tmg': ('tau', 'tmg'), 'tau_and_sigma_or_tmg': ('tau', 'sigma', 'tmg')}


def entropy_slopes(table, column='entropy_all'):
    """
    Fit the TMG of every sequence against time: the paper's sec. 2.3.

    Parameters
    ----------
    table : dict of ndarray
        The frames table (FRAME_COLUMNS).
    column : str
        The entropy column fitted.

    Returns
    -------
    list of dict
        One row per sequence: source, sequence, frames, slope (bit/s) and intercept
        (bit) of the least-squares line; a falling TMG has a negative slope.

    """
    rows = []
    seqs = np.asarray(table['sequence'])
    for name in dict.fromkeys(seqs.tolist()):
        sel = seqs == name
        t, h = np.asarray(table['t'])[sel], np.asarray(table[column])[sel]
        ok = np.isfinite(h) & np.isfinite(t)
        if ok.sum() < 2:
            continue
        slope, icpt = np.polyfit(t[ok], h[ok], 1)
        rows.append({'source': str(np.asarray(table['source'])[sel][0]), 'sequence': name,
                     'frames': int(ok.sum()), 'slope': float(slope),
                     'intercept': float(icpt)})
    return rows


def negative_share(slopes):
    """Return the proportion of negative slopes (nan when there are none)."""
    return float(np.mean([r['slope'] < 0 for r in slopes])) if slopes else math.nan


DISTANCE_BINS = ((0.0, 1.5), (1.5, 3.0), (3.0, 5.0), (5.0, math.inf))   # m


def entropy_by_distance(table, column='entropy_s100', bins=DISTANCE_BINS, thresholds=()):
    """
    Summarise the TMG of the frames by their distance to the wall ahead.

    Parameters
    ----------
    table : dict of ndarray
        The frames table (FRAME_COLUMNS); frames without a distance (NaN) are left out.
    column : str
        The entropy column.
    bins : sequence of (float, float)
        Distance bins [lo, hi) in m.
    thresholds : sequence of float
        Entropy thresholds (bit): each row gives the share of its frames below each.

    Returns
    -------
    list of dict
        One row per bin with frames: lo, hi (m), frames, median, p10, p90 (bit) and
        ``below`` (a list: the share of frames below each threshold).

    """
    d = np.asarray(table['distance'], np.float64)
    h = np.asarray(table[column], np.float64)
    rows = []
    for lo, hi in bins:
        sel = (d >= lo) & (d < hi) & np.isfinite(h)
        if not sel.any():
            continue
        x = h[sel]
        rows.append({'lo': lo, 'hi': hi, 'frames': int(sel.sum()),
                     'median': float(np.median(x)), 'p10': float(np.percentile(x, 10)),
                     'p90': float(np.percentile(x, 90)),
                     'below': [float(np.mean(x < t)) for t in thresholds]})
    return rows


def format_distance_table(rows, thresholds=()):
    """Return a text table of :func:`entropy_by_distance` rows."""
    head = (f'{"distance (m)":>13}{"frames":>8}{"median":>8}{"p10":>7}{"p90":>7}' +
            ''.join(f'{f"< {t:.3g}":>9}' for t in thresholds))
    lines = [head]
    for r in rows:
        span = f'{r["lo"]:g}-{r["hi"]:g}' if math.isfinite(r['hi']) else f'>= {r["lo"]:g}'
        lines.append(f'{span:>13}{r["frames"]:>8}{r["median"]:>8.2f}{r["p10"]:>7.2f}'
                     f'{r["p90"]:>7.2f}' + ''.join(f'{100 * b:>8.1f}%' for b in r['below']))
    return '\n'.join(lines)


# ------------------------------------------------------------------- sec. 3.2 ROC / AUC
def cue_values(table, entropy='entropy_s100'):
    """Return the thresholded cue arrays; a value at which the cue cannot fire is NaN."""
    tau = np.asarray(table['tau'], np.float64).copy()
    tau[~(tau >= 0)] = np.nan                              # 0 <= tau_OF: receding never fires
    return {'tau': tau, 'sigma': np.asarray(table['tau_sigma'], np.float64),
            'tmg': np.asarray(table[entropy], np.float64)}


LABEL_EPS = 1e-9      # s: times-to-contact are compared at 1 ns


def labels(table, tau_star):
    """
    Return the positives: 0 <= true time-to-contact < tau_star, at 1 ns resolution.

    A frame 1 s before contact at 30 Hz is (N - i) / 30 = 1.0 in a folder and
    t_N - t_i = 0.9999999999999996 from a video's timestamps: compared at 1 ns, both are
    the same frame at the boundary (not positive at tau* = 1 s).
    """
    ttc = np.asarray(table['ttc_true'], np.float64)
    return (ttc > -LABEL_EPS) & (ttc < tau_star - LABEL_EPS)


def ranks(x):
    """
    Quantile rank of each finite value, (1 + number of smaller values) / n; NaN -> +inf.

    Equal values share the lowest rank: ``x < threshold`` fires on all of them at once.
    """
    from scipy.stats import rankdata
    x = np.asarray(x, np.float64)
    out = np.full(len(x), np.inf)
    ok = np.isfinite(x)
    if ok.any():
        out[ok] = rankdata(x[ok], method='min') / ok.sum()
    return out


def rule_score(rule, cues):
    """
    Return the quantile q above which a frame fires under the equal-quantile sweep (+inf: never).

    ``and`` is the max of the cues' ranks, ``or`` the min.
    """
    r = {k: ranks(cues[k]) for k in RULE_CUES[rule]}
    if rule in ('tau', 'tmg'):
        return r[rule]
    if rule == 'tau_and_sigma':
        return np.maximum(r['tau'], r['sigma'])
    if rule == 'tau_or_tmg':
        return np.minimum(r['tau'], r['tmg'])
    return np.minimum(np.maximum(r['tau'], r['sigma']), r['tmg'])


def roc(rule, cues, y):
    """
    Return the ROC of a rule's equal-quantile sweep (scikit-learn's ``roc_curve``).

    Parameters
    ----------
    rule : str
        One of RULES.
    cues : dict of ndarray
        ``tau``, ``sigma`` (s) and ``tmg`` (bit) per frame (:func:`cue_values`).
    y : ndarray of bool
        The frames that are positive (true time-to-contact below tau*).

    Returns
    -------
    fpr, tpr : ndarray
        The curve.
    auc : float
        The area under it.

    """
    from sklearn.metrics import auc, roc_curve
    score = rule_score(rule, cues)
    # a frame that can never fire is ranked below every frame that can
    s = np.where(np.isfinite(score), -score, -2.0)
    fpr, tpr, _ = roc_curve(y, s)
    return fpr, tpr, float(auc(fpr, tpr))


def threshold_grid(x, levels=24, extra=()):
    """Candidate thresholds of a cue: its quantiles, just above its maximum, and extras."""
    x = np.asarray(x, np.float64)
    x = x[np.isfinite(x)]
    if not len(x):
        return np.array(sorted(set(extra)), np.float64)
    q = np.quantile(x, np.linspace(0, 1, levels + 1)[1:])
    top = np.nextafter(x.max(), np.inf)
    return np.unique(np.concatenate([q, [top], np.asarray(extra, np.float64)]))


def _fires_lt(x, thresholds):
    """Boolean matrix (thresholds x frames) of x < threshold (NaN never)."""
    x = np.asarray(x, np.float64)
    with np.errstate(invalid='ignore'):
        return x[None, :] < np.asarray(thresholds)[:, None]


def rule_points(rule, cues, y, grids):
    """
    Every threshold combination of a rule on the grids: (thresholds, tp, fp).

    ``thresholds`` is an array of shape (combinations, cues of the rule) in RULE_CUES order.
    """
    names = RULE_CUES[rule]
    masks = [_fires_lt(cues[k], grids[k]) for k in names]
    y = np.asarray(y, bool)
    if len(names) == 1:
        fire = masks[0]
        idx = np.arange(len(grids[names[0]]))[:, None]
    elif rule == 'tau_and_sigma':
        fire = (masks[0][:, None, :] & masks[1][None, :, :]).reshape(-1, len(y))
        idx = np.stack(np.meshgrid(*[np.arange(len(grids[k])) for k in names],
                                   indexing='ij'), -1).reshape(-1, 2)
    elif rule == 'tau_or_tmg':
        fire = (masks[0][:, None, :] | masks[1][None, :, :]).reshape(-1, len(y))
        idx = np.stack(np.meshgrid(*[np.arange(len(grids[k])) for k in names],
                                   indexing='ij'), -1).reshape(-1, 2)
    else:
        return _points_and_or(cues, y, grids, masks)
    tp = (fire & y).sum(1)
    fp = (fire & ~y).sum(1)
    th = np.stack([np.asarray(grids[k])[idx[:, i]] for i, k in enumerate(names)], 1)
    return th, tp, fp


def _points_and_or(cues, y, grids, masks):
    """(tau and sigma) or tmg over the grids, one (tau, sigma) pair at a time."""
    gt, gs, gm = (np.asarray(grids[k]) for k in ('tau', 'sigma', 'tmg'))
    tmg = masks[2]                                     # (len gm, frames)
    th, tps, fps = [], [], []
    for i in range(len(gt)):
        ab = masks[0][i][None, :] & masks[1]           # (len gs, frames)
        for j in range(len(gs)):
            fire = ab[j][None, :] | tmg                # (len gm, frames)
            tps.append((fire & y).sum(1))
            fps.append((fire & ~y).sum(1))
            th.append(np.stack([np.full(len(gm), gt[i]), np.full(len(gm), gs[j]), gm], 1))
    return np.concatenate(th), np.concatenate(tps), np.concatenate(fps)


def envelope(fpr, tpr):
    """
    Return the upper envelope of ROC points, from (0, 0) to (1, 1): (fpr, tpr, auc).

    At each false-positive rate, the best true-positive rate of any point at or below it;
    the points are joined by straight lines, as a ROC curve's are (scikit-learn's ``auc``).
    """
    from sklearn.metrics import auc
    order = np.lexsort((-np.asarray(tpr), np.asarray(fpr)))
    f = np.concatenate([[0.0], np.asarray(fpr)[order], [1.0]])
    t = np.maximum.accumulate(np.concatenate([[0.0], np.asarray(tpr)[order], [1.0]]))
    keep = np.concatenate([np.diff(f) > 0, [True]])      # one point per FPR: the best
    return f[keep], t[keep], float(auc(f[keep], t[keep]))


def default_grids(cues, levels=24):
    """Threshold grids of every cue (quantiles), with the paper's literal values added."""
    from ..control.paper import LITERAL
    return {'tau': threshold_grid(cues['tau'], levels, [LITERAL['tau_max']]),
            'sigma': threshold_grid(cues['sigma'], levels,
                                    [LITERAL['tau_sigma_max']]),
            'tmg': threshold_grid(cues['tmg'], levels,
                                  [LITERAL['entropy_threshold']])}


def auc_table(table, tau_stars=TAU_STARS, rules=RULES, entropy='entropy_s100', levels=24):
    """
    Return the AUC of every rule at every tau*: the paper's sec. 3.2 table.

    Parameters
    ----------
    table : dict of ndarray
        The frames table (FRAME_COLUMNS).
    tau_stars : sequence of float
        The times-to-contact (s) below which a frame is positive.
    rules : sequence of str
        Of RULES.
    entropy : str
        The TMG column the rules use.
    levels : int
        Quantile levels of each cue's threshold grid (the envelope).

    Returns
    -------
    list of dict
        rule, tau_star (s), auc (equal-quantile sweep), auc_envelope, n_pos, n_neg.

    """
    cues = cue_values(table, entropy)
    grids = default_grids(cues, levels)
    rows = []
    for ts in tau_stars:
        y = labels(table, ts)
        n_pos, n_neg = int(y.sum()), int((~y).sum())
        for rule in rules:
            if n_pos == 0 or n_neg == 0:
                a = ae = math.nan
            else:
                a = roc(rule, cues, y)[2]
                _, tp, fp = rule_points(rule, cues, y, grids)
                ae = envelope(fp / n_neg, tp / n_pos)[2]
            rows.append({'rule': rule, 'tau_star': ts, 'auc': a, 'auc_envelope': ae,
                         'n_pos': n_pos, 'n_neg': n_neg})
    return rows


def format_auc_table(rows, key='auc'):
    """Return a text table like the paper's tables 1-2: one row per tau*, one column per rule."""
    rules = list(dict.fromkeys(r['rule'] for r in rows))
    head = f'{"tau*":>5} ' + ''.join(f'{RULE_SHORT[r]:>17}' for r in rules)
    lines = [head]
    for ts in dict.fromkeys(r['tau_star'] for r in rows):
        vals = {r['rule']: r[key] for r in rows if r['tau_star'] == ts}
        best = max((v for v in vals.values() if math.isfinite(v)), default=math.nan)
        cells = ''.join(f'{(f"{vals[r]:.3f}" + ("*" if vals[r] == best else " ")):>17}'
                        for r in rules)
        lines.append(f'{TAU_STAR_NAMES.get(ts, f"{ts:.3g}"):>5} {cells}')
    lines.append('(* the best rule at that tau*)')
    return '\n'.join(lines)
