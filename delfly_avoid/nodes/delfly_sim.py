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
Node delfly_sim: the simulated DelFly, its camera and the vehicle end of MAVLink.

In real time (the default) it flies at camera_rate_hz on the steady clock and stamps the
frames with the node clock. With ``lockstep`` it is the clock: sim time starts at
LOCKSTEP_EPOCH, it publishes /clock before each frame and renders frame k+1 only once the
pipeline has answered frame k (rudder/command stamped with frame k, and a MAVLink
override with that command received), or after ``lockstep_timeout``. A frame without an
answer is sent again every RESEND s, so a message lost while the nodes start costs nothing.
"""

from collections import deque
import json
import math
import sys
import time

from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Path
from rclpy.clock import Clock
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Image
from std_msgs.msg import Float32, String
from visualization_msgs.msg import MarkerArray

from .common import run
from .diagnostics import Diagnostics, Stats, STEADY, throttled_error
from .markers import collision_markers, path_message, room_markers
from .messages import history_qos, sensor_qos, stamp_seconds, time_msg
from .parameters import Parameters
from .. import topics as T
from ..sim.mav_vehicle import VehicleLink
from ..sim.system import FIRST_FRAME, FLIGHT_OVER, LOCKSTEP_EPOCH, RUDDER_FROM
from ..sim.vehicle import VehicleConfig
from ..sim.world import load_room, World
from ..vision.images import fill_image_msg
from ..vision.lens import lens_of


RESEND = 0.25              # s (wall clock): a lock-step frame not yet answered goes again
PATH_PERIOD = 0.5          # s (sim time): sim/path goes out this often, and at the end
PATH_RATE_HZ = 10.0        # the poses sim/path keeps: one a 0.1 s of flight ...
PATH_POSES = 3000          # ... the newest 3000 (5 min): a message costs ~7 ms to send then


class DelflySimNode(Node):
    """Fly the vehicle at camera_rate_hz; publish the camera and the ground truth."""

    def __init__(self):
        super().__init__('delfly_sim')
        self.stats = Stats()
        self.params = Parameters(self, 'delfly_sim', self._prepare, self._apply)
        v = self.params.values
        self.world = self.params.prepared
        self.link = VehicleLink(v['mavlink_connection'], override_timeout=v['override_timeout'])
        self.pub_img = self.create_publisher(Image, T.CAMERA, sensor_qos(5))

        def truth(kind, topic):      # with a history: a late recorder misses nothing
            return self.create_publisher(kind, topic, history_qos(topic))
        self.pub_pose = truth(PoseStamped, T.SIM_POSE)
        self.pub_tti = truth(Float32, T.SIM_TIME_TO_IMPACT)
        self.pub_dist = truth(Float32, T.SIM_DISTANCE_AHEAD)
        self.pub_collision = truth(String, T.SIM_COLLISION)
        self.pub_rudder = truth(Float32, T.SIM_RUDDER)
        # what a viewer draws: the room (latched), the path flown, the collisions
        self.pub_room = truth(MarkerArray, T.SIM_ROOM)
        self.pub_path = truth(Path, T.SIM_PATH)
        self.pub_collision_markers = truth(MarkerArray, T.SIM_COLLISION_MARKERS)
        self._path = deque(maxlen=PATH_POSES)
        self._path_sent = -math.inf
        self._collisions_at = []
        self._publish_room()
        self._rudder_from = 'pilot'
        steady = Clock(clock_type=STEADY)
        self.lockstep = v['lockstep']
        if self.lockstep:
            self.pub_clock = self.create_publisher(ClockMsg, T.CLOCK, 10)
            answer = T.RUDDER if v['lockstep_answer'] == 'rudder' else T.FLOW
            self.sub_answer = self.create_subscription(Vector3Stamped, answer,
                                                       self._on_answer, 10)
            self._frame = None         # (stamp, Image, wall time sent, last sent) in flight
            self._answer = None        # rudder/command of the frame in flight
            self._ready_since = None
            self._waiting_since = None
            self.timer = self.create_timer(0.002, self._lockstep_tick, clock=steady)
        else:
            self.timer = self.create_timer(1.0 / v['camera_rate_hz'], self._step,
                                           clock=steady)
        self.diagnostics = Diagnostics(self, self._status)

    def _prepare(self, v):
        """Build the World of a proposed parameter set (ValueError refuses it)."""
        room = load_room(v['room'])          # RoomError (a ValueError) says why
        cfg = VehicleConfig(speed=v['speed'], yaw_time_constant=v['yaw_time_constant'],
                            max_yaw_rate_deg_s=v['max_yaw_rate_deg_s'],
                            draft_deg_s=v['draft_deg_s'], height=v['height'])
        lens = lens_of(v['fov_horizontal_deg'], v['lens_model'])   # ValueError says why
        return World(room, cfg, seed=v['seed'], degradation=v['degradation'],
                     fps=v['camera_rate_hz'], start_delay=v['start_delay'], lens=lens)

    def _apply(self, world, changed):
        v = self.params.values
        old = self.world
        if old.room.name == world.room.name:
            # a live change keeps the flight going: the pose, the count and the sim time
            world.vehicle.state = old.vehicle.state
            world.vehicle.collisions = old.vehicle.collisions
            world.frames = round(old.t / world.dt)
            world.t = world.frames * world.dt
        new_room = old.room.name != world.room.name
        self.world = world
        if new_room:
            self._path.clear()
            self._collisions_at = []
            self._publish_room()
        if 'mavlink_connection' in changed:
            self.link.close()
            self.link = VehicleLink(v['mavlink_connection'])
        self.link.timeout = v['override_timeout']
        if 'camera_rate_hz' in changed and not self.lockstep:
            self.timer.timer_period_ns = int(1e9 / v['camera_rate_hz'])
            self.timer.reset()

    def _over(self):
        """Return True (once saying so) when the flight has lasted stop_after."""
        stop = self.params['stop_after']
        if stop <= 0 or self.world.t < stop - 1e-9:
            return False
        self.timer.cancel()
        self._publish_path()                 # the whole flight, before the end is said
        self.get_logger().info(
            f'{FLIGHT_OVER} ({self.world.t:.2f} s, {self.world.vehicle.collisions} '
            f'collisions, {self.stats.counts.get("lockstep_timeouts", 0)} frames without '
            'an answer)')
        return True

    def _step(self):
        """Real time: fly one frame with the rudder in effect, then publish it."""
        t0 = time.perf_counter()
        self.link.poll()
        rudder = self.link.rudder()
        taken = []          # the next frame's stamp, read once: a collision carries it too

        def stamp_of_next():
            if not taken:
                taken.append(self.get_clock().now().to_msg())
            return taken[0]
        self._advance(rudder, stamp_of_next)
        if not self._over():
            self._publish(stamp_of_next(), rudder)
        self.stats.processed(time.perf_counter() - t0)

    def _advance(self, rudder, stamp_of_next):
        """Fly one frame; publish a collision with the stamp of the frame after it."""
        collision = self.world.step(rudder)
        if collision is not None:
            # 'stamp': the stamp of the frame that shows the relaunch (the pose's, too)
            doc = {k: round(v, 3) if isinstance(v, float) else v for k, v in collision.items()}
            doc['stamp'] = stamp_seconds(stamp_of_next())
            self.pub_collision.publish(String(data=json.dumps(doc)))
            self._collisions_at.append((collision['x'], collision['y']))
            self.pub_collision_markers.publish(collision_markers(
                self._collisions_at, self.world.vehicle.state.z, stamp_of_next()))
            self.get_logger().warning(f'collision {collision["count"]} at '
                                      f'({collision["x"]:.2f}, {collision["y"]:.2f})')

    def _lockstep_stamp(self):
        return time_msg(LOCKSTEP_EPOCH + self.world.t)

    def _lockstep_tick(self):
        """Lock-step: send the frame, wait for its answer (or the timeout), fly on."""
        now = time.monotonic()
        if self._frame is None:
            if self._over() or not self._ready(now):
                return
            stamp = self._lockstep_stamp()
            self.pub_clock.publish(ClockMsg(clock=stamp))
            img = self._publish(stamp, self.link.rudder())
            self._frame, self._answer = [stamp, img, now, now], None
            return
        stamp, img, sent, last = self._frame
        self.link.poll()
        first = self.world.frames == 0
        answered = self._answered(stamp)
        if answered or (not first and now - sent > self.params['lockstep_timeout']):
            if not answered:
                self.stats.count('lockstep_timeouts')
                throttled_error(self, f'lock-step: no answer to the frame of '
                                      f'{stamp_seconds(stamp):.3f} s in '
                                      f'{self.params["lockstep_timeout"]:.2f} s; flying on')
            t0 = time.perf_counter()
            self._advance(self.link.rudder(), self._lockstep_stamp)
            self.stats.processed(time.perf_counter() - t0)
            self._frame = None
            self._lockstep_tick()                    # the next frame at once
        elif now - last > RESEND:
            # not answered yet: the first frame (the flight starts when the pipeline
            # answers it) or one whose message was lost; the nodes answer a frame once
            self.stats.count('frames_resent')
            self.pub_img.publish(img)
            self._frame[3] = now

    def _truth_readers(self):
        """Return the fewest subscribers matched on one of the ground-truth topics."""
        return min(p.get_subscription_count() for p in (
            self.pub_pose, self.pub_tti, self.pub_dist, self.pub_collision, self.pub_rudder))

    def _ready(self, now):
        """
        Return whether the lock-step flight may start.

        It may once someone takes the camera, every ground-truth topic has
        truth_subscribers subscribers, and one second has passed since. A recorder that is
        matched only after a short flight has ended would miss the whole truth (it
        happened in 2 s flights), so the flight waits for it.
        """
        if self._ready_since is None:
            want = self.params['truth_subscribers']
            if self.count_subscribers(T.CAMERA) == 0 or self._truth_readers() < want:
                self._waiting_since = self._waiting_since or now
                if now - self._waiting_since > 10.0:
                    self.get_logger().warning(
                        f'lock-step: waiting for a camera subscriber and {want} subscriber(s) '
                        f'of each sim/* topic (truth_subscribers) before the first frame',
                        throttle_duration_sec=10.0)
                return False
            self._ready_since = now
        return now - self._ready_since >= 1.0

    def _answered(self, stamp):
        """Return whether frame ``stamp`` is answered (a rudder answer: and at the vehicle)."""
        a = self._answer
        if a is None or a.header.stamp != stamp:
            return False
        if self.params['lockstep_answer'] == 'optic_flow':
            return True
        if self.link.override is None:       # released or not yet heard: the pilot's 0
            return a.vector.x == 0.0
        # the override the vehicle end holds is the command (either sign: reverse)
        return abs(abs(self.link.override) - abs(a.vector.x)) <= 1.5 / self.link.half

    def _on_answer(self, msg):
        if self._frame is not None and msg.header.stamp == self._frame[0]:
            self._answer = msg

    def _publish(self, stamp, rudder):
        """Publish the current frame and the ground truth with ``stamp``; return the image."""
        world = self.world
        s = world.vehicle.state
        img = fill_image_msg(Image(), world.frame, self.params['encoding'], stamp,
                             'delfly_camera')
        self.pub_img.publish(img)
        if self.stats.counts.get('published', 0) == 0:
            self.get_logger().info(FIRST_FRAME)    # the demo counts its flight from here
        self.stats.count('published')
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, 'map'
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = s.x, s.y, s.z
        pose.pose.orientation.z = math.sin(s.yaw / 2)
        pose.pose.orientation.w = math.cos(s.yaw / 2)
        self.pub_pose.publish(pose)
        if world.frames % max(1, round(self.params['camera_rate_hz'] / PATH_RATE_HZ)) == 0:
            self._path.append(pose)
        if world.t - self._path_sent >= PATH_PERIOD - 1e-9:
            self._publish_path()
        self.pub_tti.publish(Float32(data=world.vehicle.time_to_impact()))
        self.pub_dist.publish(Float32(data=world.vehicle.distance_ahead()))
        self.pub_rudder.publish(Float32(data=rudder))
        source = 'pilot' if self.link.override is None else 'ground station'
        if source != self._rudder_from:
            self._rudder_from = source
            self.get_logger().info(f'{RUDDER_FROM} {source} (sim time {world.t:.3f} s)')
        return img

    def _publish_room(self):
        self.pub_room.publish(room_markers(self.world.room, self.get_clock().now().to_msg()))

    def _publish_path(self):
        if self._path:
            self.pub_path.publish(path_message(self._path, self._path[-1].header.stamp))
        self._path_sent = self.world.t

    def on_shutdown(self):
        """Close the vehicle's MAVLink socket."""
        self.link.close()

    def _status(self):
        rate, mean_ms, max_ms = self.stats.take_window()
        s = self.world.vehicle.state
        link = self.link
        return Diagnostics.OK, 'flying', {
            'rate_hz': float(rate), 'step_ms_mean': mean_ms, 'step_ms_max': max_ms,
            'room': self.world.room.name, 'x': s.x, 'y': s.y, 'yaw_deg': math.degrees(s.yaw),
            'collisions': self.world.vehicle.collisions,
            'rudder_from': 'ground station' if link.override is not None else 'pilot',
            'overrides_accepted': link.accepted, 'overrides_rejected': link.rejected,
            'releases': link.releases, 'sim_time_s': self.world.t,
            'lockstep': self.lockstep,
            'lockstep_timeouts': self.stats.counts.get('lockstep_timeouts', 0),
            'frames_resent': self.stats.counts.get('frames_resent', 0),
        }


def main(args=None):
    """Run the delfly_sim node."""
    return run(DelflySimNode, args)


if __name__ == '__main__':
    sys.exit(main())
