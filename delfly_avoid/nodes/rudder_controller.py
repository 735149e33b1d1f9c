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

"""Node rudder_controller: the avoidance policy (fig. 6 or adaptive), cues to rudder/command."""

from collections import OrderedDict
import functools
import json
import sys
import time

from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from std_msgs.msg import Header, String

from .common import run
from .diagnostics import Diagnostics, Stats
from .messages import cue_message, decode_cue, history_qos, stamp_seconds, time_msg
from .parameters import Parameters
from .. import cues as C
from .. import topics as T
from ..control import ControlConfig, RudderController


class RudderControllerNode(Node):
    """
    Decide once per image and publish rudder/command, and avoidance/event on a turn.

    A command goes out at once for every image decided and on every change (a turn's
    steps), stamped with the image; the rate_hz timer, restarted by every command, repeats
    it only when no command went out for 1 / rate_hz (images slower than rate_hz). While
    the inputs are stale it finds that out at rate_hz, and nothing goes out.
    """

    def __init__(self):
        super().__init__('rudder_controller')
        self.stats = Stats()
        self.last = None
        self._published = None
        self._last_report_time = None
        self.params = Parameters(self, 'rudder_controller', self._prepare, self._apply)
        self.controller = RudderController(self.params.prepared)
        self._image_stamps = OrderedDict()   # float stamp -> the image's own Time message
        self.pub_cmd = self.create_publisher(Vector3Stamped, T.RUDDER, 10)
        self.pub_event = self.create_publisher(String, T.EVENT, history_qos(T.EVENT))
        # the cues of the table the policy reads, each through the one path of _on_cue
        self.subs = {}
        self._subscribe()
        self.timer = self.create_timer(1.0 / self.params['rate_hz'], self._tick)
        self.diagnostics = Diagnostics(self, self._status)

    @staticmethod
    def _prepare(v):
        cfg = ControlConfig.from_params(v)
        reason = cfg.check()
        if reason:
            raise ValueError(reason)
        return cfg

    def _apply(self, cfg, changed):
        self.controller.config = cfg   # thresholds change in flight; a running turn goes on
        self._subscribe()
        if 'rate_hz' in changed:
            self.timer.cancel()
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / self.params['rate_hz'], self._tick)

    def _subscribe(self):
        """
        Subscribe to the cues the policy reads: an image's own and its ``needs``.

        A cue no policy in use reads is not subscribed to, so its node neither computes
        nor sends it (``messages.cue_answers``); a new policy or side rule set while
        running brings its cues in and lets the others go.
        """
        wanted = {name for name, cue in C.TABLE.items() if cue.sync == C.DECIDED or
                  cue.sync == C.SAMPLED} | set(self.controller.policy.needs)
        for name in set(self.subs) - wanted:
            self.destroy_subscription(self.subs.pop(name))
        for name in sorted(wanted - set(self.subs), key=list(C.TABLE).index):
            cue = C.TABLE[name]
            self.subs[name] = self.create_subscription(
                T.message_class(cue.message), cue.topic, functools.partial(self._on_cue, cue),
                10)

    def _now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _stamp(self, msg):
        """Return the cue's image stamp (s); an unset stamp counts as arriving now."""
        t = stamp_seconds(msg.header.stamp)
        if t == 0.0:
            return self._now()
        self._image_stamps[t] = msg.header.stamp      # to stamp the commands exactly
        while len(self._image_stamps) > 64:
            self._image_stamps.popitem(last=False)
        return t

    def _command_msg(self, command, image):
        """Return rudder/command, stamped with the image (stamp in s) it answers."""
        stamp = self._image_stamps.get(image) if image is not None else None
        if stamp is None:
            stamp = time_msg(image if image is not None else self._now())
        return cue_message(Header(stamp=stamp), command, 0.0, 0.0)

    def _on_cue(self, cue, msg):
        """Record one cue of one image (any row of the cue table) and decide."""
        self.stats.count(f'{cue.name}_received')
        stamp = self._stamp(msg)
        if cue.sync == C.DECIDED and self._published is not None and \
                stamp == self._published[1]:
            # the cues of an image already answered, sent again (a lock-step frame
            # resent): the answer goes out again, in case the first was lost
            self.stats.count('repeats_answered')
            self.pub_cmd.publish(self._command_msg(*self._published[:2]))
            return
        self.controller.update(cue.name, stamp, decode_cue(cue, msg))
        if cue.partner and not self.controller.sync.needs:
            return                       # no image waits for a cue of this kind
        self._decide(immediate=True)

    def _tick(self):
        self._decide(immediate=False)

    def _decide(self, immediate):
        d = self.controller.step(self._now())
        if d.note:
            self.get_logger().warning(f'{d.note} (a bag replayed in a loop?)')
        if d.event is not None:
            self.pub_event.publish(String(data=json.dumps(d.event.as_dict())))
            self.get_logger().info(f'turn started by {"+".join(d.event.cues)}: '
                                   f'{json.dumps(d.event.as_dict())}')
        if d.blocked_by_gate:
            self.stats.count('gate_blocked')
        if d.command is None:
            if self.last is None or self.last.command is not None:
                self.get_logger().warning(f'inputs stale ({", ".join(d.stale)}): '
                                          'no rudder commands, the pilot has the rudder')
        else:
            # every newly decided image and every change go out at once, stamped with the
            # image; the timer only keeps commands coming when images are slower than it
            last = self._published
            now = time.monotonic()
            if last is None or d.command != last[0] or (immediate and d.stamp != last[1]) or \
                    (not immediate and now - last[2] >= 0.9 / self.params['rate_hz']):
                self.pub_cmd.publish(self._command_msg(d.command, d.stamp))
                self._published = (d.command, d.stamp, now)
                # the keep-alive is due 1 / rate_hz after the last command: while images
                # come faster, the timer never wakes the node (a wake-up costs ~0.5 ms)
                self.timer.reset()
        if d.command is None:
            self._published = None
        self.last = d

    def _clock_still(self):
        """Return True when the node's (sim) clock has not moved since the last report."""
        now = self._now()
        still = self._last_report_time is not None and now == self._last_report_time
        self._last_report_time = now
        return still

    def _status(self):
        d = self.last
        c = self.stats.counts
        still = self._clock_still()
        sync = self.controller.sync
        if d is None or d.command is None:
            level = Diagnostics.WARN
            text = 'inputs stale: not commanding the rudder' + (
                f' ({", ".join(d.stale)})' if d else '')
        else:
            level, text = Diagnostics.OK, f'{d.state}, command {d.command:+.2f}'
        if still:              # the 1 Hz report runs on the steady clock: time stands still
            level = Diagnostics.WARN
            text = ('the node clock stands still (use_sim_time without /clock?): ' + text)
        values = {'state': d.state if d else 'starting', 'clock_stands_still': still,
                  'time_jumps_back': sync.time_jumps,
                  'turns': self.controller.turns,
                  'detections_blocked_by_yaw_gate': self.controller.gate_blocks,
                  'late_images': sync.late_images,
                  'appearance_waits': sync.appearance_waits,
                  'appearance_given_up': sync.appearance_given_up,
                  'controller': self.controller.config.controller,
                  'halves_waits': sync.halves_waits,
                  'repeats_answered': c.get('repeats_answered', 0),
                  **{f'{name}_received': c.get(f'{name}_received', 0) for name in C.TABLE}}
        values.update(self.controller.values)
        return level, text, values


def main(args=None):
    """Run the rudder_controller node."""
    return run(RudderControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
