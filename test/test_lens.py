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

"""The lens: its projection, the wide lens rendered, the optic flow through it, the flight."""

import math

from delfly_avoid import system
from delfly_avoid.sim.camera import Camera, Degradation
from delfly_avoid.sim.lockstep import cue_cores, FlightConfig, fly
from delfly_avoid.sim.world import load_room, Room, single_wall
from delfly_avoid.vision.lens import camera_lens, Lens, lens_of, LENSES
from delfly_avoid.vision.optic_flow import FlowConfig, OpticFlow
import numpy as np
import pytest

WIDE = camera_lens('wide')


def test_the_equidistant_lens_puts_a_ray_f_theta_from_the_centre():
    """Known answer: 120 deg over 160 px is f = 80 / (pi / 3) px per rad, square pixels."""
    f = 80 / (math.pi / 3)
    assert WIDE.fx == pytest.approx(f) and WIDE.fy == pytest.approx(f)
    # a ray 60 deg to the right on the centre row lands on the image's right edge
    assert WIDE.project(math.tan(math.radians(60)), 0.0) == pytest.approx((160.0, 60.0))
    # a ray 30 deg off the axis along the diagonal: f * 30 deg from the centre
    u = v = math.tan(math.radians(30)) / math.sqrt(2)
    x, y = WIDE.project(u, v)
    assert math.hypot(x - 80, y - 60) == pytest.approx(f * math.radians(30))
    assert x - 80 == pytest.approx(y - 60)
    # a pixel r px from the centre looks r / f rad off the axis
    for r in (5.0, 40.0, 79.0):
        uu, vv = WIDE.rays(80 + r * 0.6, 60 + r * 0.8)
        assert math.atan(math.hypot(uu, vv)) == pytest.approx(r / f)
        assert uu / vv == pytest.approx(0.75)
    # the vertical field of view of square pixels: 120 px at f px per rad = 90 deg
    assert math.degrees(2 * 60 / WIDE.fy) == pytest.approx(90.0)


def test_the_pinhole_is_the_delfly_camera_and_the_mappings_invert():
    pin = lens_of()
    assert pin.fx == pytest.approx(80 / math.tan(math.radians(61.3) / 2))
    assert pin.fy == pytest.approx(60 / math.tan(math.radians(46.0) / 2))
    assert pin.project(math.tan(math.radians(61.3 / 2)), 0.0)[0] == pytest.approx(160.0)
    rng = np.random.default_rng(1)
    pts = rng.uniform((0, 0), (160, 120), (50, 2))
    for lens in (pin, WIDE):
        u, v = lens.rays(pts[:, 0], pts[:, 1])
        assert np.allclose(np.stack(lens.project(u, v), 1), pts)
        assert np.allclose(lens.from_pinhole(lens.to_pinhole(pts)), pts)
    assert np.array_equal(pin.to_pinhole(pts), pts)
    # the wide lens seen as a pinhole: the edge of the centre row at f tan(60 deg)
    edge = WIDE.to_pinhole([[160.0, 60.0], [80.0, 60.0]])
    assert edge[0, 0] - edge[1, 0] == pytest.approx(WIDE.fx * math.tan(math.radians(60)))
    assert edge[1, 0] == pytest.approx(WIDE.pinhole_width() / 2)


@pytest.mark.parametrize('fov, model', [(170.0, 'equidistant'), (180.0, 'pinhole'),
                                        (0.0, 'pinhole'), (90.0, 'fisheye')])
def test_a_lens_that_cannot_be_is_refused_with_its_reason(fov, model):
    with pytest.raises(ValueError, match='lens'):
        Lens(fov, model=model)
    with pytest.raises(ValueError):
        OpticFlow(FlowConfig(fov_horizontal_deg=fov, lens_model=model))


@pytest.mark.parametrize('distance, half_width', [(2.0, 0.5), (3.0, 2.0), (1.0, 1.5)])
def test_the_wide_lens_renders_a_wall_where_its_rays_meet_it(distance, half_width):
    """Every pixel whose ray (lens.rays) meets the wall is the wall, at depth D: no other."""
    room = Room({'name': 'one', 'height': 2.6,
                 'walls': [{'from': [distance, half_width], 'to': [distance, -half_width],
                            'texture': 'noise', 'seed': 1, 'scale': 1.0}]})
    cam, z = Camera(room, lens=WIDE), 1.2
    depth, what, _ = cam.depth(0.0, 0.0, z, 0.0)
    xs, ys = np.meshgrid(np.arange(160) + 0.5, np.arange(120) + 0.5)
    u, v = WIDE.rays(xs, ys)
    expected = ((np.abs(u) <= half_width / distance) & (z - v * distance >= 0)
                & (z - v * distance <= room.height))
    assert np.array_equal(what == 0, expected) and expected.sum() > 500
    assert np.allclose(depth[expected], distance)
    # the wall's vertical edges bow outwards off the centre row (barrel distortion):
    # on the centre row the edge is f atan(w / D) px from the centre
    row = what[60] == 0
    edge = WIDE.fx * math.atan(half_width / distance)
    assert abs(row.sum() - 2 * edge) <= 2
    top = np.flatnonzero(what.any(axis=1) & (what == 0).any(axis=1))[0]
    assert (what[top] == 0).sum() < row.sum()


@pytest.mark.parametrize('room', ['office', 'generated:3', 'generated:aisles:1'])
def test_the_wide_lens_finds_the_wall_of_every_pixel_as_ray_casting_each_does(room):
    room = load_room(room)
    cam = Camera(room, lens=WIDE)
    x, y = room.start_pose[:2]
    for yaw in np.linspace(0, 2 * math.pi, 13):
        dx, dy = cam.column_rays(x, y, yaw)
        t, s, seg = cam._pixel_hits(x, y, yaw, dx, dy)
        t2, s2, seg2 = (a.reshape(dx.shape) for a in
                        room.ray_hits(x, y, dx.ravel(), dy.ravel()))
        hit = np.isfinite(t2)
        assert np.array_equal(np.isfinite(t), hit)
        assert np.allclose(t[hit], t2[hit]) and np.allclose(s[hit], s2[hit])


def test_the_pinhole_lens_renders_the_delfly_camera_bit_for_bit():
    room = load_room('office')
    x, y = room.start_pose[:2]
    a, b = Camera(room), Camera(room, lens=lens_of())
    assert np.array_equal(a.render(x, y, 1.2, 0.4), b.render(x, y, 1.2, 0.4))


def approach(lens, degradation, yaw_rate=0.0, frames=90):
    """Fly at 1 m/s at a wall 6 m ahead; return tau_OF's relative errors and the yaws."""
    room = single_wall(6.0, texture='noise')
    cam = Camera(room, lens=camera_lens(lens))
    flow = OpticFlow(FlowConfig.from_params(LENSES[lens]))
    deg = Degradation(degradation, seed=3)
    errors, yaws = [], []
    for k in range(frames):
        t = k / 30
        est = flow.update(deg.apply(cam.render(0.5 + t, 0.3, 1.2, yaw_rate * t), t), t)
        if k > 5 and est.valid:
            errors.append(abs(est.tau - (5.5 - t)) / (5.5 - t))
            yaws.append(est.yaw_rate)
    return np.array(errors), np.array(yaws)


@pytest.mark.parametrize('degradation', [0.0, 0.5])
def test_the_wide_lens_measures_tau_as_well_as_the_delfly_camera(degradation):
    """Straight at a wall: tau_OF's median error on the wide lens within the pinhole's."""
    wide, _ = approach('wide', degradation)
    pin, _ = approach('delfly', degradation)
    assert len(wide) == len(pin) == 84
    assert np.median(wide) <= max(np.median(pin), 0.03)
    assert np.median(wide) < 0.06


def test_the_wide_lens_measures_the_yaw_in_every_part_of_its_image():
    """A yaw turns every bearing alike: on the wide lens the yaw rate is exact."""
    room = load_room('office')
    x, y = room.start_pose[:2]
    cam = Camera(room, lens=WIDE)
    for rate in (1.0, -0.5):
        flow = OpticFlow(FlowConfig.from_params(LENSES['wide']))
        yaws, fires = [], 0
        for k in range(40):
            est = flow.update(cam.render(x, y, 1.2, rate * k / 30).astype(np.uint8), k / 30)
            if k > 5:
                yaws.append(est.yaw_rate)
                fires += 0 <= est.tau < 2 and est.tau_sigma < 2
        assert np.median(yaws) == pytest.approx(rate, rel=0.02)
        assert fires == 0                     # turning on the spot is no obstacle


def test_a_flight_with_the_wide_lens_gives_every_core_the_same_lens():
    cfg = FlightConfig(room='office', duration=2.0, lens='wide')
    flow, _, _, _, ctl = cue_cores(cfg)
    assert flow.lens.distorted and flow.config.fov_horizontal_deg == 120.0
    assert ctl.config.fov_horizontal_deg == 120.0
    f = fly(cfg)
    assert f.summary()['flight_time_s'] == pytest.approx(2.0, abs=0.05)
    assert np.isfinite(f.rows['tau']).sum() > 30
    # the nodes of the simulation get the same lens from the launch argument
    assert system.lens_parameters('delfly_sim', 'wide') == {'fov_horizontal_deg': 120.0,
                                                            'lens_model': 'equidistant'}
    assert system.lens_parameters('optic_flow', 'wide') == LENSES['wide']
    assert system.lens_parameters('rudder_controller', 'wide') == {'fov_horizontal_deg': 120.0}
