# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
A figure like the paper's fig. 7: the flight in the floor plan, and the cues over time.

Top: the room's walls and obstacles, the trajectory from launch (X) to the end (O), the
turn points (coloured by the cue that started them) and the collisions. Bottom: tau_OF,
sigma_OF, TMG and |yaw rate| x 0.1 (deg/s) with their thresholds (dotted), the rudder
command, crosses where each variable meets its detection condition, and black crosses at
y = 0 where a turn started.
"""

import numpy as np

from .. import params as P

CUE_COLOURS = {'optic_flow': 'tab:blue', 'appearance': 'tab:green',
               'optic_flow+appearance': 'tab:purple'}


def _flight_segments(t, relaunch_times):
    """Split the trajectory at relaunches so no line jumps across the room."""
    cuts = np.searchsorted(t, relaunch_times)
    return np.split(np.arange(len(t)), cuts)


def plot_flight(room, series, turns, collisions, path, title='', thresholds=None):
    """
    Write the figure to ``path`` (PNG).

    ``series`` maps 'pose' -> (t, x, y) and 'tau', 'tau_sigma', 'entropy', 'yaw_rate',
    'command' -> (t, values); ``turns`` and ``collisions`` are dicts with t, x, y (and
    'cues' for turns).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    th = dict(P.defaults('rudder_controller'), **(thresholds or {}))
    fig = plt.figure(figsize=(10, 10))
    ax = fig.add_axes([0.08, 0.47, 0.84, 0.48])
    for x1, y1, x2, y2 in room.segments:
        ax.plot([x1, x2], [y1, y2], color='k', lw=2)
    tp, xp, yp = (np.asarray(a) for a in series['pose'])
    for seg in _flight_segments(tp, [c['t'] for c in collisions]):
        if len(seg):
            ax.plot(xp[seg], yp[seg], color='0.4', lw=1)
    if len(xp):
        ax.plot(xp[0], yp[0], 'kx', ms=12, mew=3, label='launch (X)')
        ax.plot(xp[-1], yp[-1], 'ko', ms=10, mfc='none', mew=2, label='end (O)')
    for key, colour in CUE_COLOURS.items():
        pts = [tr for tr in turns if '+'.join(tr['cues']) == key]
        if pts:
            ax.plot([p['x'] for p in pts], [p['y'] for p in pts], 'o', color=colour,
                    label=f'turn ({key.replace("_", " ")})')
    if collisions:
        ax.plot([c['x'] for c in collisions], [c['y'] for c in collisions], 'r*', ms=14,
                label='collision')
    ax.set_aspect('equal')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_title(title or f'DelFly flight in the {room.name} room')
    ax.legend(loc='upper right', fontsize=8, framealpha=0.85)

    bx = fig.add_axes([0.08, 0.05, 0.84, 0.34])
    t_all = np.concatenate([np.asarray(series[k][0]) for k in ('tau', 'entropy', 'command')
                            if len(series[k][0])] or [np.zeros(1)])
    t0 = float(np.min(t_all)) if len(t_all) else 0.0

    def curve(key, **kw):
        t, v = (np.asarray(a, float) for a in series[key])
        if key == 'yaw_rate':
            v = 0.1 * np.degrees(np.abs(v))
        bx.plot(t - t0, v, **kw)
        return t - t0, v
    t, tau = curve('tau', color='navy', lw=1, label='tau_OF (s)')
    _, sig = curve('tau_sigma', color='red', lw=0.8, ls='-.', label='sigma_OF (s)')
    te, ent = curve('entropy', color='green', lw=1.2, label='TMG (bits)')
    ty, yaw = curve('yaw_rate', color='deepskyblue', lw=0.8, ls='--',
                    label='|yaw rate| x 0.1 (deg/s)')
    curve('command', color='purple', lw=1.5, label='rudder command c')
    bx.axhline(th['tau_max'], color='navy', ls=':', lw=0.8)
    bx.axhline(th['tau_sigma_max'], color='red', ls=':', lw=0.8)
    bx.axhline(th['entropy_threshold'], color='green', ls=':', lw=0.8)
    bx.axhline(0.1 * th['yaw_rate_gate_deg_s'], color='deepskyblue', ls=':', lw=0.8)
    n = min(len(tau), len(sig))
    with np.errstate(invalid='ignore'):
        ok_tau = (tau[:n] >= 0) & (tau[:n] < th['tau_max'])
        ok_sig = sig[:n] < th['tau_sigma_max']
        ok_ent = ent < th['entropy_threshold']
    bx.plot(t[:n][ok_tau], tau[:n][ok_tau], 'x', color='navy', ms=3)
    bx.plot(t[:n][ok_sig], sig[:n][ok_sig], 'x', color='red', ms=3)
    bx.plot(te[ok_ent], ent[ok_ent], 'x', color='green', ms=3)
    if turns:
        bx.plot([tr['t'] - t0 for tr in turns], [0.0] * len(turns), 'kx', ms=9, mew=2,
                label='turn started')
    for c in collisions:
        bx.axvline(c['t'] - t0, color='r', lw=1)
    bx.set_ylim(-1.0, 6.0)
    bx.set_xlabel('time (s)')
    bx.set_ylabel('value')
    bx.legend(loc='upper right', fontsize=7, ncol=3, framealpha=0.85)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def flight_series(flight):
    """Return plot_flight's series from a lock-step Flight."""
    r = flight.rows
    return {'pose': (r['t'], r['x'], r['y']),
            **{k: (r['t'], r[k]) for k in ('tau', 'tau_sigma', 'entropy', 'yaw_rate',
                                           'command')}}
