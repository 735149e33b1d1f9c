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

from . import common
from ..images import fill_image_msg
from ..sim.camera import Camera, Degradation
from ..sim.mav_vehicle import VehicleLink
from ..sim.vehicle import Vehicle, VehicleConfig
from ..sim.world import load_room


class DelflySimNode(Node):
    """Fly the vehicle at camera_rate_hz; publish the camera and the ground truth."""

    def __init__(self):
        super().__init__('delfly_sim')
        self.stats = common.Stats()
        self.link = None
        self.params = common.Parameters(self, 'delfly_sim', self._apply)
        self._apply(self.params.values)
        self.pub_img = self.create_publisher(Image, 'camera/image_raw', common.sensor_qos(5))
        self.pub_pose = self.create_publisher(PoseStamped, 'sim/pose', 10)
        self.pub_tti = self.create_publisher(Float32, 'sim/time_to_impact', 10)
        self.pub_dist = self.create_publisher(Float32, 'sim/distance_ahead', 10)
        self.pub_collision = self.create_publisher(String, 'sim/collision', 10)
        self.pub_rudder = self.create_publisher(Float32, 'sim/rudder', 10)
        self.timer = self.create_timer(1.0 / self.params['camera_rate_hz'], self._step,
                                       clock=Clock(clock_type=common.STEADY))
        self.diagnostics = common.Diagnostics(self, self._status)

    def _apply(self, v):
        try:
            room = load_room(v['room'])
        except (OSError, ValueError, KeyError) as e:
            return f'cannot load room {v["room"]!r}: {e}'
        cfg = VehicleConfig(speed=v['speed'], yaw_time_constant=v['yaw_time_constant'],
                            max_yaw_rate_deg_s=v['max_yaw_rate_deg_s'],
                            draft_deg_s=v['draft_deg_s'], height=v['height'])
        if self.link is None or v['mavlink_connection'] != self.link_connection:
            link = VehicleLink(v['mavlink_connection'], override_timeout=v['override_timeout'])
            if self.link is not None:
                self.link.close()
            self.link, self.link_connection = link, v['mavlink_connection']
        self.link.timeout = v['override_timeout']
        keep = getattr(self, 'vehicle', None)
        self.room, self.camera = room, Camera(room)
        self.degradation = Degradation(v['degradation'], seed=v['seed'],
                                       frame_rate=v['camera_rate_hz'])
        self.vehicle = Vehicle(room, cfg, seed=v['seed'])
        if keep is not None and keep.room.name == room.name:
            self.vehicle.state = keep.state          # a live change keeps the flight going
            self.vehicle.collisions = keep.collisions
        self.t_sim = getattr(self, 't_sim', 0.0)
        if hasattr(self, 'timer') and v['camera_rate_hz'] != self.params['camera_rate_hz']:
            self.timer.timer_period_ns = int(1e9 / v['camera_rate_hz'])
            self.timer.reset()
        return None

    def _step(self):
        t0 = time.perf_counter()
        dt = 1.0 / self.params['camera_rate_hz']
        self.link.poll()
        rudder = self.link.rudder()
        veh = self.vehicle
        self.t_sim += dt
        if self.t_sim > self.params['start_delay']:
            veh.step(rudder, dt)
        stamp = self.get_clock().now().to_msg()
        if veh.collided():
            veh.collisions += 1
            s = veh.state
            self.pub_collision.publish(String(data=json.dumps(
                {'t': round(self.t_sim, 3), 'x': round(s.x, 3), 'y': round(s.y, 3),
                 'count': veh.collisions})))
            self.get_logger().warning(f'collision {veh.collisions} at ({s.x:.2f}, {s.y:.2f})')
            veh.state = veh.launch()
        s = veh.state
        gray = self.degradation.apply(self.camera.render(s.x, s.y, s.z, s.yaw), self.t_sim)
        self.pub_img.publish(fill_image_msg(Image(), gray, self.params['encoding'], stamp,
                                            'delfly_camera'))
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, 'map'
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = s.x, s.y, s.z
        pose.pose.orientation.z = math.sin(s.yaw / 2)
        pose.pose.orientation.w = math.cos(s.yaw / 2)
        self.pub_pose.publish(pose)
        self.pub_tti.publish(Float32(data=veh.time_to_impact()))
        self.pub_dist.publish(Float32(data=veh.distance_ahead()))
        self.pub_rudder.publish(Float32(data=rudder))
        self.stats.processed(time.perf_counter() - t0)

    def on_shutdown(self):
        """Close the vehicle's MAVLink socket."""
        if self.link is not None:
            self.link.close()

    def _status(self):
        rate, mean_ms, max_ms = self.stats.take_window()
        s = self.vehicle.state
        link = self.link
        return common.Diagnostics.OK, 'flying', {
            'rate_hz': float(rate), 'step_ms_mean': mean_ms, 'step_ms_max': max_ms,
            'room': self.room.name, 'x': s.x, 'y': s.y, 'yaw_deg': math.degrees(s.yaw),
            'collisions': self.vehicle.collisions,
            'rudder_from': 'ground station' if link.override is not None else 'pilot',
            'overrides_accepted': link.accepted, 'overrides_rejected': link.rejected,
            'releases': link.releases,
        }


def main(args=None):
    """Run the delfly_sim node."""
    common.run(DelflySimNode, args)


if __name__ == '__main__':
    main()
