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
The paper's evaluation (secs. 2.3 and 3.2) and the calibration of the thresholds, by job.

* :mod:`.sequences`: labelled approach sequences, frames with their time and true
  time-to-contact, from an image folder, a video or a rosbag2 bag (the simulator's
  sources live in ``sim/`` and give the same :class:`Sequence`); :func:`compute_cues`,
  per frame tau_OF, sigma_OF, yaw rate and the TMG entropy (all positions and s = 100).
* :mod:`.roc`: sec. 2.3, :func:`entropy_slopes`, one least-squares line per sequence,
  and :func:`entropy_by_distance`, TMG by the distance to the wall;
  sec. 3.2, :func:`roc` and :func:`auc_table` for the paper's five rules at the six tau*.
* :mod:`.calibration`: :func:`calibrate`, the thresholds of the flight rule at a
  documented operating point.

Everything is also importable from here (``from delfly_avoid import evaluation as E``).
May import the cores (``base``, ``vision``, ``cues``, ``topics``, ``control``); ``sim``
makes its sequences.

How a rule with several thresholds is swept (the paper does not say):
each cue is replaced by its quantile rank over the evaluated frames (in (0, 1], equal
values sharing the lowest; a frame on which a cue cannot fire, NaN or tau_OF < 0, gets
rank +inf). Every
threshold is then the same quantile q of its own cue: ``x < quantile_q(x)`` is
``rank(x) < q``, so ``A and B`` fires when ``max(rank_A, rank_B) < q`` and ``A or B``
when ``min(rank_A, rank_B) < q``. Sweeping q from 0 to 1 gives one ROC curve per rule,
computed with scikit-learn's ``roc_curve``; for one cue it is that cue's ordinary ROC.
Beside it, the *envelope* AUC is the area under the best true-positive rate reachable at
each false-positive rate by any combination of thresholds on a grid of quantiles of each
cue (points joined by straight lines): what the best tuning of that rule can reach, an
optimistic figure since it is chosen on the data it is scored on.

A frame is positive when its true time-to-contact is below tau* (and not negative). The
rules use tau_OF's detection form of the controller, 0 <= tau_OF < threshold.
No rclpy in this package.
"""

from .calibration import (calibrate, CALIBRATED, Calibration, params_yaml)
from .roc import (auc_table, cue_values, default_grids, DISTANCE_BINS, entropy_by_distance,
                  entropy_slopes, envelope, format_auc_table, format_distance_table,
                  LABEL_EPS, labels, negative_share, ranks, roc, RULE_CUES,
                  RULE_LABELS, rule_points, rule_score, RULE_SHORT, RULES, TAU_STAR_NAMES,
                  TAU_STARS, threshold_grid)
from .sequences import (bag_sequences, check_contact, compute_cues, concat, FRAME_COLUMNS,
                        frame_numbers, images_folder, labelled_folder, read_frames_csv,
                        read_gray, Sequence, TEXT_COLUMNS, VIDEO_EXTENSIONS, video_sequence,
                        write_frames_csv)
from ..vision.capture import IMAGE_EXTENSIONS, image_files, natural_key

__all__ = ['auc_table', 'bag_sequences', 'calibrate', 'CALIBRATED', 'Calibration',
           'check_contact', 'compute_cues', 'concat', 'cue_values', 'default_grids',
           'DISTANCE_BINS', 'entropy_by_distance', 'entropy_slopes', 'envelope',
           'format_auc_table', 'format_distance_table', 'FRAME_COLUMNS', 'frame_numbers',
           'IMAGE_EXTENSIONS', 'image_files', 'images_folder', 'LABEL_EPS', 'labelled_folder',
           'labels', 'natural_key', 'negative_share', 'params_yaml', 'ranks', 'read_frames_csv',
           'read_gray', 'roc', 'RULE_CUES', 'RULE_LABELS', 'rule_points', 'rule_score',
           'RULE_SHORT', 'RULES', 'Sequence', 'TAU_STAR_NAMES', 'TAU_STARS', 'TEXT_COLUMNS',
           'threshold_grid', 'VIDEO_EXTENSIONS', 'video_sequence', 'write_frames_csv']
