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
The calibration of the flight rule's thresholds at a documented operating point.

:func:`calibrate` picks (tau_max, tau_sigma_max, entropy_threshold) of ``(tau_OF and
sigma_OF) or TMG`` with the most true positives at a false-positive rate of at most
``max_fpr``; :func:`params_yaml` writes them as the thresholds of the policies named (by
default the paper's). No rclpy.
"""

from dataclasses import dataclass

import numpy as np

from .roc import cue_values, default_grids, labels, rule_points

# the paper policy's parameter each cue's threshold is (paper.<name> on rudder_controller)
CALIBRATED = {'tau_max': 'tau', 'tau_sigma_max': 'sigma', 'entropy_threshold': 'tmg'}


@dataclass
class Calibration:
    """Thresholds of the flight rule at an operating point, and how they were found."""

    tau_max: float
    tau_sigma_max: float
    entropy_threshold: float
    tau_star: float
    max_fpr: float
    tpr: float
    fpr: float
    n_pos: int
    n_neg: int

    def thresholds(self):
        """Return the three thresholds by name (the paper policy's parameter names)."""
        return {'tau_max': float(self.tau_max), 'tau_sigma_max': float(self.tau_sigma_max),
                'entropy_threshold': float(self.entropy_threshold)}

    def params(self, policies=('paper',)):
        """Return the rudder_controller parameters: the thresholds of each policy named."""
        return {f'{p}.{k}': v for p in policies for k, v in self.thresholds().items()}


def calibrate(table, tau_star=4 / 3, max_fpr=0.05, entropy='entropy_s100', levels=24,
              grids=None):
    """
    Pick (tau_max, tau_sigma_max, entropy_threshold) of ``(tau and sigma) or TMG``.

    The operating point: the most true positives among the combinations on the grids
    whose false-positive rate is at most ``max_fpr``; ties go to fewer false positives,
    then to the first combination in grid order (tau, sigma, TMG ascending).

    Parameters
    ----------
    table : dict of ndarray
        The frames table (FRAME_COLUMNS).
    tau_star : float
        A frame is positive when its true time-to-contact is below this (s).
    max_fpr : float
        The highest false-positive rate allowed, in [0, 1].
    entropy : str
        The TMG column the rule uses.
    levels : int
        Quantile levels of each cue's grid (when ``grids`` is None).
    grids : dict of ndarray, optional
        The candidate thresholds of ``tau``, ``sigma`` (s) and ``tmg`` (bit).

    Returns
    -------
    Calibration
        The thresholds (s, s, bit), the operating point and the counts.

    """
    cues = cue_values(table, entropy)
    grids = grids or default_grids(cues, levels)
    y = labels(table, tau_star)
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    if n_pos == 0 or n_neg == 0:
        raise ValueError(f'calibration needs positives and negatives at tau* = {tau_star}')
    th, tp, fp = rule_points('tau_and_sigma_or_tmg', cues, y, grids)
    ok = fp <= max_fpr * n_neg
    if not ok.any():
        raise ValueError(f'no threshold combination has a false-positive rate <= {max_fpr}')
    cand = np.flatnonzero(ok)
    # lexsort: last key first; the first combination in grid order among equals
    best = cand[np.lexsort((cand, fp[cand], -tp[cand]))[0]]
    return Calibration(*(float(v) for v in th[best]), tau_star=tau_star, max_fpr=max_fpr,
                       tpr=float(tp[best] / n_pos), fpr=float(fp[best] / n_neg),
                       n_pos=n_pos, n_neg=n_neg)


def params_yaml(cal, comment='', policies=('paper',)):
    """
    Return a params file with the calibrated rudder_controller section (any namespace).

    The three thresholds go to each of ``policies`` (its ``<policy>:`` mapping, as ROS 2
    params files nest dotted names).
    """
    lines = [f'# {c}' for c in comment.splitlines()] if comment else []
    lines += ['/**/rudder_controller:', '  ros__parameters:']
    for policy in policies:
        lines.append(f'    {policy}:')
        lines += [f'      {k}: {v!r}' for k, v in cal.thresholds().items()]
    return '\n'.join(lines) + '\n'
