# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Node delfly_sim: the simulated DelFly, its camera and the vehicle end of MAVLink."""

import json
import math
import time

from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Float32, String

from .common import run
from .diagnostics import Diagnostics, Stats, STEADY
from .messages import sensor_qos, stamp_seconds
from .parameters import Parameters
from .. import topics as T
from ..images import fill_image_msg
from ..sim.mav_vehicle import VehicleLink
from ..sim.vehicle import VehicleConfig
from ..sim.world import load_room, World


FIRST_FRAME = 'first camera frame published'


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
        self.pub_pose = self.create_publisher(PoseStamped, T.SIM_POSE, 10)
        self.pub_tti = self.create_publisher(Float32, T.SIM_TIME_TO_IMPACT, 10)
        self.pub_dist = self.create_publisher(Float32, T.SIM_DISTANCE_AHEAD, 10)
        self.pub_collision = self.create_publisher(String, T.SIM_COLLISION, 10)
        self.pub_rudder = self.create_publisher(Float32, T.SIM_RUDDER, 10)
        self.timer = self.create_timer(1.0 / v['camera_rate_hz'], self._step,
                                       clock=Clock(clock_type=STEADY))
        self.diagnostics = Diagnostics(self, self._status)

    def _prepare(self, v):
        """Build the World of a proposed parameter set (ValueError refuses it)."""
        room = load_room(v['room'])          # RoomError (a ValueError) says why
        cfg = VehicleConfig(speed=v['speed'], yaw_time_constant=v['yaw_time_constant'],
                            max_yaw_rate_deg_s=v['max_yaw_rate_deg_s'],
                            draft_deg_s=v['draft_deg_s'], height=v['height'])
        return World(room, cfg, seed=v['seed'], degradation=v['degradation'],
                     fps=v['camera_rate_hz'], start_delay=v['start_delay'])

    def _apply(self, world, changed):
        v = self.params.values
        old = self.world
        if old.room.name == world.room.name:
            # a live change keeps the flight going: the pose, the count and the sim time
            world.vehicle.state = old.vehicle.state
            world.vehicle.collisions = old.vehicle.collisions
            world.frames = round(old.t / world.dt)
            world.t = world.frames * world.dt
        self.world = world
        if 'mavlink_connection' in changed:
            self.link.close()
            self.link = VehicleLink(v['mavlink_connection'])
        self.link.timeout = v['override_timeout']
        if 'camera_rate_hz' in changed:
            self.timer.timer_period_ns = int(1e9 / v['camera_rate_hz'])
            self.timer.reset()

    def _step(self):
        t0 = time.perf_counter()
        self.link.poll()
        rudder = self.link.rudder()
        world = self.world
        collision = world.step(rudder)
        stamp = self.get_clock().now().to_msg()
        if collision is not None:
            # 'stamp': the stamp of the frame that shows the relaunch (the pose's, too)
            doc = {k: round(v, 3) if isinstance(v, float) else v for k, v in collision.items()}
            doc['stamp'] = stamp_seconds(stamp)
            self.pub_collision.publish(String(data=json.dumps(doc)))
            self.get_logger().warning(f'collision {collision["count"]} at '
                                      f'({collision["x"]:.2f}, {collision["y"]:.2f})')
        s = world.vehicle.state
        self.pub_img.publish(fill_image_msg(Image(), world.frame, self.params['encoding'],
                                            stamp, 'delfly_camera'))
        if self.stats.counts.get('processed', 0) == 0:
            self.get_logger().info(FIRST_FRAME)    # the demo counts its flight from here
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, 'map'
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = s.x, s.y, s.z
        pose.pose.orientation.z = math.sin(s.yaw / 2)
        pose.pose.orientation.w = math.cos(s.yaw / 2)
        self.pub_pose.publish(pose)
        self.pub_tti.publish(Float32(data=world.vehicle.time_to_impact()))
        self.pub_dist.publish(Float32(data=world.vehicle.distance_ahead()))
        self.pub_rudder.publish(Float32(data=rudder))
        self.stats.processed(time.perf_counter() - t0)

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
            'releases': link.releases,
        }


def main(args=None):
    """Run the delfly_sim node."""
    run(DelflySimNode, args)


if __name__ == '__main__':
    main()
