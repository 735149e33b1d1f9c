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

"""Node texton_entropy: the appearance variation cue (TMG) on camera/image_raw."""

import sys
import time

from rclpy.node import Node

from .common import run
from .diagnostics import Diagnostics, Stats
from .messages import cue_answers, cue_publishers, image_header, ImageInput
from .parameters import Parameters
from ..base.timing import RateGate
from ..vision.textons import default_dictionary_path, TextonDictionary, TextonEntropy


class TextonEntropyNode(Node):
    """Publish the TMG entropy (bits) of the newest frame at rate_hz, with its stamp."""

    def __init__(self):
        super().__init__('texton_entropy')
        self.stats = Stats()
        self._dictionary = None          # (path, TextonDictionary) in use
        self.params = Parameters(self, 'texton_entropy', self._prepare, self._apply)
        self._dictionary, self.engine = self.params.prepared
        self.gate = RateGate(self.params['rate_hz'])
        # every cue of the table computed from the appearance, in the order a frame's go out
        self.cue_pubs = cue_publishers(self, 'appearance')
        self.input = ImageInput(self, self.stats, self._on_frame, gate=self.gate,
                                transport=self.params['image_transport'])
        self.diagnostics = Diagnostics(self, self._status)
        self.get_logger().info(f'texton_entropy: {self.engine.dictionary.n} textons from '
                               f'{self._dictionary[0]}, s={self.params["samples"]}, '
                               f'{self.params["rate_hz"]} Hz')

    def _prepare(self, v):
        """Load the dictionary and build the engine of a proposed set (ValueError refuses)."""
        path = v['dictionary'] or default_dictionary_path()
        if self._dictionary is not None and self._dictionary[0] == path:
            dictionary = self._dictionary[1]
        else:        # read the file only when the path changes; DictionaryError: ValueError
            dictionary = TextonDictionary.load(path)
        engine = TextonEntropy(dictionary, v['samples'], v['image_width'],
                               v['image_height'], v['random_seed'], v['profile_columns'],
                               v['fov_horizontal_deg'], v['column_samples'])
        return (path, dictionary), engine

    def _apply(self, prepared, changed):
        self._dictionary, self.engine = prepared
        if 'rate_hz' in changed:
            self.gate.set_rate(self.params['rate_hz'])

    def _on_frame(self, gray, t, msg):
        t0 = time.perf_counter()
        out = self.engine.output(gray, self.params['half_samples'])
        self.input.answer(*cue_answers(self.cue_pubs, image_header(msg, t), out))
        self.stats.processed(time.perf_counter() - t0)

    def _status(self):
        rate, mean_ms, max_ms = self.stats.take_window()
        c = self.stats.counts
        level, text = Diagnostics.OK, 'ok'
        if c.get('frames_received', 0) == 0:
            level, text = Diagnostics.WARN, 'no images received'
        elif rate == 0:
            level, text = Diagnostics.WARN, 'no frame processed in the last second'
        return level, text, {
            'rate_hz': float(rate), 'target_rate_hz': self.params['rate_hz'],
            'processing_ms_mean': mean_ms, 'processing_ms_max': max_ms,
            'frames_received': c.get('frames_received', 0),
            'frames_processed': c.get('processed', 0),
            'frames_dropped': c.get('frames_skipped', 0) + c.get('frames_bad', 0),
            'frames_bad': c.get('frames_bad', 0),
            'samples': self.params['samples'], 'dictionary': self._dictionary[0],
        }


def main(args=None):
    """Run the texton_entropy node."""
    return run(TextonEntropyNode, args)


if __name__ == '__main__':
    sys.exit(main())
