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

"""Node optic_flow: tau_OF, sigma_OF and yaw rate from every camera frame; the overlay."""

import math
import sys
import time

from rclpy.node import Node

from .common import run
from .diagnostics import Diagnostics, Stats
from .messages import cue_answers, cue_publishers, image_header, ImageInput
from .overlay import CueOverlay
from .parameters import Parameters
from ..vision.optic_flow import FlowConfig, OpticFlow
from ..vision.overlay import config_of, PARAMS as OVERLAY_PARAMS

OVERLAY_NAMES = frozenset(p.name for p in OVERLAY_PARAMS)


class OpticFlowNode(Node):
    """
    Publish the optic-flow cues of every frame: each row of the cue table of its source.

    tau_OF, sigma_OF (s) and the yaw rate (rad/s) as one message (optic_flow/cues); before
    it, the time-to-impact of the frame's two halves and the FoE (optic_flow/halves).
    When ``overlay_rate_hz`` > 0, after them, the frame with its cues drawn (``~/overlay``).
    """

    def __init__(self):
        super().__init__('optic_flow')
        self.stats = Stats()
        self.last = None
        self.params = Parameters(self, 'optic_flow', self._prepare, self._apply)
        self.flow = self.params.prepared[0]
        # every cue of the table computed from the optic flow, in the order a frame's go out
        self.cue_pubs = cue_publishers(self, 'optic_flow')
        self.input = ImageInput(self, self.stats, self._on_frame,
                                transport=self.params['image_transport'])
        self.overlay = CueOverlay(self, self.params.prepared[1])
        self.diagnostics = Diagnostics(self, self._status)

    @staticmethod
    def _prepare(v):
        if v['min_features'] > v['max_features']:
            raise ValueError('min_features must not exceed max_features')
        return OpticFlow(FlowConfig.from_params(v)), config_of(v)

    def _apply(self, prepared, changed):
        flow, overlay = prepared
        if changed - OVERLAY_NAMES:
            self.flow = flow                # a new config restarts tracking
        self.overlay.configure(overlay)     # the overlay alone changes nothing of the cues

    def _on_frame(self, gray, t, msg):
        t0 = time.perf_counter()
        est = self.flow.update(gray, t)
        header = image_header(msg, t)
        self.input.answer(*cue_answers(self.cue_pubs, header, self.flow.output(gray, est)))
        self.stats.processed(time.perf_counter() - t0)
        self.overlay.frame(self.flow.frame, est, header, t)
        if est.reason.startswith('time jumped back'):
            self.stats.count('tracking_restarts')
            self.get_logger().warning('frame time jumped back: optic-flow tracking restarted')
        if not est.valid:
            self.stats.count('no_estimate')
        self.last = est

    def _status(self):
        rate, mean_ms, max_ms = self.stats.take_window()
        c = self.stats.counts
        est = self.last
        level, text = Diagnostics.OK, 'ok'
        if c.get('frames_received', 0) == 0:
            level, text = Diagnostics.WARN, 'no images received'
        elif est is not None and not est.valid:
            level, text = Diagnostics.WARN, f'no estimate: {est.reason}'
        return level, text, {
            'rate_hz': float(rate), 'processing_ms_mean': mean_ms,
            'processing_ms_max': max_ms,
            'tracked_vectors': est.vectors if est else 0,
            'tau_s': est.tau if est else math.nan,
            'frames_received': c.get('frames_received', 0),
            'frames_processed': c.get('processed', 0),
            'frames_bad': c.get('frames_bad', 0),
            'frames_without_estimate': c.get('no_estimate', 0),
            'tracking_restarts': c.get('tracking_restarts', 0),
            'overlay_published': self.overlay.published,
        }


def main(args=None):
    """Run the optic_flow node."""
    return run(OpticFlowNode, args)


if __name__ == '__main__':
    sys.exit(main())
