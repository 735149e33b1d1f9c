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
A figure like the paper's fig. 7: the flight in the floor plan, and the cues over time.

Top: the room's walls and obstacles, the trajectory from launch (X) to the end (O), the
turn points (coloured by the cue that started them, with an arrow to the side the turn
went) and the collisions. Bottom: tau_OF, sigma_OF (dots, so that its spikes do not hide
tau_OF), TMG and |yaw rate| x 0.1 (deg/s) with their thresholds (dotted, each in the
legend with its value), the rudder command, crosses where each variable meets its
detection condition, black crosses at y = 0 where a turn started and red lines at the
collisions; the legend sits beside the panel, off the data.
"""

import math

import numpy as np

from ..control import ControlConfig

CUE_COLOURS = {'optic_flow': 'tab:blue', 'appearance': 'tab:green',
               'optic_flow+appearance': 'tab:purple', 'half': 'tab:cyan',
               'optic_flow+half': 'tab:olive', 'appearance+half': 'tab:brown',
               'optic_flow+appearance+half': 'tab:pink'}
# the colours of the other combinations (half_appearance, flow_lost, ...), by name
OTHER_COLOURS = ['tab:gray', 'gold', 'navy', 'teal', 'magenta', 'lime', 'maroon', 'black']
TURN_COLOURS = {'right': 'tab:orange', 'left': 'tab:red'}
Y_RANGE = (-1.0, 6.0)          # the lower panel: tau_OF and TMG stay readable


def thresholds_of(params):
    """Return the detection thresholds of the policy in use (NaN where it has none)."""
    cfg = ControlConfig.from_params(params or {})
    own = cfg.policies[cfg.controller]
    return {'controller': cfg.controller, **{
        key: getattr(own, key, math.nan)
        for key in ('tau_max', 'tau_sigma_max', 'entropy_threshold', 'yaw_rate_gate_deg_s')}}


def turn_groups(turns):
    """
    Return [(cues, colour, turns)]: the turns by the combination of cues that fired them.

    Every combination gets its own colour: CUE_COLOURS' first, in their order, then the
    others (half_appearance, flow_lost, ...) sorted, in OTHER_COLOURS.
    """
    by_key = {}
    for tr in turns:
        by_key.setdefault('+'.join(tr['cues']), []).append(tr)
    listed = [k for k in CUE_COLOURS if k in by_key]
    others = sorted(set(by_key) - set(CUE_COLOURS))
    colours = [CUE_COLOURS[k] for k in listed] + [
        OTHER_COLOURS[i % len(OTHER_COLOURS)] for i in range(len(others))]
    return [(k, c, by_key[k]) for k, c in zip(listed + others, colours)]


def flight_segments(t, relaunch_times):
    """
    Split the trajectory at relaunches so no line jumps across the room.

    ``relaunch_times`` are the times of the first pose after each relaunch (a collision's
    t: in the lock-step runner the next frame, in the demo the relaunch frame's stamp).
    Returns index arrays, one per stretch flown.
    """
    cuts = np.searchsorted(t, relaunch_times, side='left')
    return np.split(np.arange(len(t)), cuts)


def _floor_plan(ax, room, series, turns, collisions, title):
    """Draw the room, the trajectory, the turns and the collisions (the upper panel)."""
    for x1, y1, x2, y2 in room.segments:
        ax.plot([x1, x2], [y1, y2], color='k', lw=2)
    tp, xp, yp = (np.asarray(a) for a in series['pose'][:3])
    for seg in flight_segments(tp, [c['t'] for c in collisions]):
        if len(seg):
            ax.plot(xp[seg], yp[seg], color='0.4', lw=1)
    if len(xp):
        ax.plot(xp[0], yp[0], 'kx', ms=12, mew=3, label='launch (X)')
        ax.plot(xp[-1], yp[-1], 'ko', ms=10, mfc='none', mew=2, label='end (O)')
    for key, colour, pts in turn_groups(turns):
        ax.plot([p['x'] for p in pts], [p['y'] for p in pts], 'o', color=colour,
                label=f'turn ({key.replace("_", " ")})')
    _turn_arrows(ax, series['pose'], turns)
    if collisions:
        ax.plot([c['x'] for c in collisions], [c['y'] for c in collisions], 'r*', ms=14,
                label='collision')
    ax.set_aspect('equal')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_title(title or f'DelFly flight in the {room.name} room')
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize=8)   # off the room


def _detections(bx, th, tau_series, sigma_series, entropy_series):
    """Draw the thresholds and a cross where each cue meets its condition (lower panel)."""
    (t, tau), (ts, sig), (te, ent) = tau_series, sigma_series, entropy_series
    for value, colour, text in (
            (th['tau_max'], 'navy', f'tau_max = {th["tau_max"]:.3g} s'),
            (th['tau_sigma_max'], 'red', f'tau_sigma_max = {th["tau_sigma_max"]:.3g} s'),
            (th['entropy_threshold'], 'green',
             f'entropy threshold = {th["entropy_threshold"]:.3g} bits'),
            (0.1 * th['yaw_rate_gate_deg_s'], 'deepskyblue',
             f'yaw gate = {th["yaw_rate_gate_deg_s"]:.3g} deg/s (x 0.1)')):
        bx.axhline(value, color=colour, ls=':', lw=0.9, label=text)
    n = min(len(tau), len(sig))
    with np.errstate(invalid='ignore'):
        ok_tau = (tau[:n] >= 0) & (tau[:n] < th['tau_max'])
        ok_sig = sig[:n] < th['tau_sigma_max']
        ok_ent = ent < th['entropy_threshold']
    bx.plot(t[:n][ok_tau], tau[:n][ok_tau], 'x', color='navy', ms=3, zorder=4)
    bx.plot(ts[:n][ok_sig], sig[:n][ok_sig], 'x', color='red', ms=3, zorder=1)
    bx.plot(te[ok_ent], ent[ok_ent], 'x', color='green', ms=3, zorder=4)


def plot_flight(room, series, turns, collisions, path, title='', thresholds=None, t0=None):
    """
    Write the figure to ``path`` (PNG).

    ``series`` maps 'pose' -> (t, x, y[, yaw]) and 'tau', 'tau_sigma', 'entropy',
    'yaw_rate', 'command' -> (t, values); ``turns`` and ``collisions`` are dicts with t, x,
    y (and 'cues', 'direction' for turns). ``thresholds`` are rudder_controller parameters
    (the controller's thresholds are drawn). The time axis starts at ``t0`` (default: the
    first cue or command), so that times printed with the same ``t0`` match the figure.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    th = thresholds_of(thresholds)
    fig = plt.figure(figsize=(11, 10))
    ax = fig.add_axes([0.07, 0.47, 0.70, 0.48])
    _floor_plan(ax, room, series, turns, collisions, title)

    bx = fig.add_axes([0.07, 0.05, 0.70, 0.34])
    t_all = np.concatenate([np.asarray(series[k][0]) for k in ('tau', 'entropy', 'command')
                            if len(series[k][0])] or [np.zeros(1)])
    if t0 is None:
        t0 = float(np.min(t_all)) if len(t_all) else 0.0

    def curve(key, **kw):
        t, v = (np.asarray(a, float) for a in series[key])
        if key == 'yaw_rate':
            v = 0.1 * np.degrees(np.abs(v))
        bx.plot(t - t0, v, **kw)
        return t - t0, v
    t, tau = curve('tau', color='navy', lw=1, label='tau_OF (s)', zorder=3)
    # sigma_OF as dots, clipped to the panel: a line would draw its spikes over tau_OF
    ts, sig = (np.asarray(a, float) for a in series['tau_sigma'])
    ts = ts - t0
    bx.plot(ts, np.clip(sig, *Y_RANGE), '.', color='red', ms=1.5, alpha=0.6,
            label='sigma_OF (s), clipped', zorder=1)
    te, ent = curve('entropy', color='green', lw=1.2, label='TMG (bits)', zorder=2)
    curve('yaw_rate', color='deepskyblue', lw=0.8, ls='--',
          label='|yaw rate| x 0.1 (deg/s)', zorder=2)
    curve('command', color='purple', lw=1.5, label='rudder command c', zorder=2)
    _detections(bx, th, (t, tau), (ts, sig), (te, ent))
    if turns:
        bx.plot([tr['t'] - t0 for tr in turns], [0.0] * len(turns), 'kx', ms=9, mew=2,
                label='turn started', zorder=5)
    for k, c in enumerate(collisions):
        bx.axvline(c['t'] - t0, color='r', lw=1, label='collision' if k == 0 else None)
    bx.set_ylim(*Y_RANGE)
    bx.set_xlabel('time (s)')
    bx.set_ylabel('value')
    bx.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _turn_arrows(ax, pose, turns, length=0.45):
    """Draw from each turn point an arrow to the side the turn went (heading +-90 deg)."""
    if len(pose) < 4 or not turns:
        return
    tp, yaw = np.asarray(pose[0], float), np.asarray(pose[3], float)
    shown = set()
    for tr in turns:
        side = tr.get('direction')
        if side not in TURN_COLOURS or not len(tp):
            continue
        k = int(np.clip(np.searchsorted(tp, tr['t']), 0, len(tp) - 1))
        a = yaw[k] + (np.pi / 2 if side == 'left' else -np.pi / 2)
        ax.annotate('', xy=(tr['x'] + length * np.cos(a), tr['y'] + length * np.sin(a)),
                    xytext=(tr['x'], tr['y']),
                    arrowprops={'arrowstyle': '->', 'color': TURN_COLOURS[side], 'lw': 1.5})
        if side not in shown:
            shown.add(side)
            ax.plot([], [], '-', color=TURN_COLOURS[side], label=f'turn to the {side}')


def flight_series(flight):
    """Return plot_flight's series from a lock-step Flight."""
    r = flight.rows
    return {'pose': (r['t'], r['x'], r['y'], r['yaw']),
            **{k: (r['t'], r[k]) for k in ('tau', 'tau_sigma', 'entropy', 'yaw_rate',
                                           'command')}}


def plot_slopes(table, slopes, path, max_panels=4):
    """Fig. 4: the entropy of every sequence over time (gray) and its linear fit (red)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    sources = list(dict.fromkeys(r['source'] for r in slopes))[:max_panels] or ['']
    fig, axes = plt.subplots(1, len(sources), figsize=(4.5 * len(sources), 3.8),
                             squeeze=False)
    seqs, src = np.asarray(table['sequence']), np.asarray(table['source'])
    t_all, h_all = np.asarray(table['t']), np.asarray(table['entropy_all'])
    for ax, source in zip(axes[0], sources):
        rows = [r for r in slopes if r['source'] == source]
        for r in rows:
            sel = (seqs == r['sequence']) & (src == source)
            t = t_all[sel] - t_all[sel][0]
            ax.plot(t, h_all[sel], color='0.7', lw=0.6)
            ax.plot(t, r['intercept'] + r['slope'] * t_all[sel], color='tab:red', lw=2)
        neg = np.mean([r['slope'] < 0 for r in rows]) if rows else np.nan
        ax.set_title(f'{source}: {100 * neg:.0f} % of {len(rows)} slopes < 0', fontsize=9)
        ax.set_xlabel('time (s)')
        ax.set_ylabel('TMG entropy, all positions (bits)')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_roc(groups, entropy, path, tau_star=4 / 3):
    """Fig. 5: ROC curves of the five rules at tau* (one panel per data group)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from .. import evaluation as E
    styles = {'tau': ('tab:blue', '-'), 'tmg': ('tab:green', '-'),
              'tau_and_sigma': ('tab:red', '-.'), 'tau_or_tmg': ('goldenrod', '--'),
              'tau_and_sigma_or_tmg': ('tab:purple', ':')}
    groups = groups[:4]
    fig, axes = plt.subplots(1, len(groups), figsize=(4.5 * len(groups), 4.5), squeeze=False)
    for ax, (name, tab) in zip(axes[0], groups):
        cues, y = E.cue_values(tab, entropy), E.labels(tab, tau_star)
        if y.all() or not y.any():
            continue
        for rule in E.RULES:
            fpr, tpr, a = E.roc(rule, cues, y)
            colour, ls = styles[rule]
            ax.plot(fpr, tpr, color=colour, ls=ls, lw=1.8 if rule != 'tmg' else 1.0,
                    label=f'{E.RULE_LABELS[rule]} ({a:.3f})')
        ax.plot([0, 1], [0, 1], color='0.8', lw=0.8)
        ax.set_title(f'{name}, tau* = {tau_star:.3g} s', fontsize=9)
        ax.set_xlabel('FP ratio')
        ax.set_ylabel('TP ratio')
        ax.legend(fontsize=7, loc='lower right')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
