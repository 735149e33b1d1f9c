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

"""Simulator cores: renderer geometry, ground truth, vehicle, vehicle end of MAVLink."""

import math
import os
import time

from delfly_avoid.sim.camera import Camera, Degradation
from delfly_avoid.sim.lockstep import FlightConfig, fly
from delfly_avoid.sim.mav_vehicle import VehicleLink
from delfly_avoid.sim.vehicle import Vehicle, VehicleConfig
from delfly_avoid.sim.world import builtin_rooms, load_room, Room
from mav_peer import free_port, Peer
import numpy as np
import pytest

FX = 80 / math.tan(math.radians(61.3) / 2)
FY = 60 / math.tan(math.radians(46.0) / 2)


def one_wall(distance, half_width, height=2.6):
    return Room({'name': 'one', 'height': height,
                 'walls': [{'from': [distance, half_width], 'to': [distance, -half_width],
                            'texture': 'noise', 'seed': 1, 'scale': 1.0}]})


@pytest.mark.parametrize('distance, half_width', [(2.0, 0.5), (3.0, 1.0), (1.0, 0.25)])
def test_wall_spans_the_expected_pixels_at_its_exact_depth(distance, half_width):
    room = one_wall(distance, half_width)
    cam = Camera(room)
    z = 1.2
    depth, what, _ = cam.depth(0.0, 0.0, z, 0.0)
    u = (np.arange(160) + 0.5 - 80) / FX              # column centres, right +
    v = (np.arange(120) + 0.5 - 60) / FY              # row centres, down +
    cols = np.abs(u) <= half_width / distance          # the wall subtends +-atan(w/2 / D)
    rows = (z - v * distance >= 0) & (z - v * distance <= room.height)
    expected = np.outer(rows, cols)
    assert np.array_equal(what == 0, expected)
    assert expected.sum() == int(cols.sum()) * int(rows.sum()) > 0
    assert np.allclose(depth[expected], distance)      # fronto-parallel: depth = D
    # floor and ceiling pixels: depth from their height over the row's ray
    floor = (what == 1)
    vv = np.broadcast_to(v[:, None], depth.shape)
    assert np.allclose(depth[floor], z / vv[floor])


def test_the_rendered_plain_wall_has_the_appearance_variation_of_a_real_painted_wall():
    """
    Known answer: TMG of the plain room's walls, head on, by distance.

    At 1.2 m above the floor the 46 deg vertical view loses the floor at 1.2 / tan 23 deg =
    2.83 m from a wall straight ahead: nearer, the wall is the whole image. A real painted
    wall there still has 1.7-2.9 bits (real corridor approaches: median 2.40 under 1.5 m,
    3.19 at 3-5 m); a uniform wall would have 0. The lamps' light, the lens's vignetting,
    the wall's details (sockets, a switch, marks, doors) and the DelFly camera's noise give
    the rendered wall that variation (degradation 0.5, the flights' default; s = 100).
    """
    from delfly_avoid.vision.textons import (default_dictionary_path, TextonDictionary,
                                             TextonEntropy)
    room = load_room('plain')
    cam = Camera(room)
    tmg = TextonEntropy(TextonDictionary.load(default_dictionary_path()), samples=100)
    z, half_v = 1.2, math.radians(46.0) / 2
    assert z / math.tan(half_v) == pytest.approx(2.827, abs=1e-3)
    near, far = [], []
    for k, y in enumerate((1.5, 2.25, 3.0, 3.75, 4.5)):        # facing the wall x = 6 m
        deg = Degradation(0.5, seed=k)
        for dist in (0.6, 0.9, 1.2, 1.4):
            depth, what, _ = cam.depth(6.0 - dist, y, z, 0.0)
            assert np.all(what == 0)                          # the wall is the whole view
            near.append(tmg.entropy(deg.apply(cam.render(6.0 - dist, y, z, 0.0), k / 30)))
        for dist in (3.0, 3.5, 4.0, 4.5):
            far.append(tmg.entropy(deg.apply(cam.render(6.0 - dist, y, z, 0.0), k / 30)))
    assert 1.9 <= np.median(near) <= 2.9 and min(near) > 1.0, near
    assert 2.8 <= np.median(far) <= 3.7, far
    assert np.median(far) > np.median(near) + 0.4           # the cue: lower near the wall
    # without the camera's degradations a plain wall is still not one texton
    clean = [tmg.entropy(Degradation(0.0).apply(cam.render(5.0, y, z, 0.0), 0.0))
             for y in (2.0, 3.0, 4.0)]
    assert min(clean) > 1.0, clean


def test_photometry_known_answers():
    """The lamps' inverse-square law, the vignetting profile and the auto-exposure."""
    from delfly_avoid.sim.lighting import lamp_grid, Lighting
    light = Lighting([[0.0, 0.0]], height=3.02, ambient=0.5)      # lamp plane at z = 3 m
    up = (np.zeros(3), np.zeros(3), np.ones(3))
    e = light.irradiance(np.zeros(3), np.zeros(3), np.array([2.0, 1.0, 0.0]), *up)
    assert e == pytest.approx(np.array([1.5, 0.5 + 0.25, 0.5 + 1 / 9]) / 1.5)
    # a wall point level with the lamp, facing it: cos of the lamp's own angle is 0
    assert light.irradiance(np.array([1.0]), 0.0, 3.0, -1.0, 0.0, 0.0)[0] == \
        pytest.approx(0.5 / 1.5)
    assert light.panels(np.array([0.1, 0.2]), np.array([0.0, 0.0])).tolist() == [True, False]
    assert lamp_grid([[0, 0, 5, 0], [5, 0, 5, 5]], 2.5).tolist() == \
        [[1.25, 1.25], [1.25, 3.75], [3.75, 1.25], [3.75, 3.75]]
    assert len(lamp_grid([[3, -20, 3, 20]])) == 0           # one wall, no room: no lamps
    # a uniform wall, evenly lit: the lens's vignetting alone, the mean at the exposure
    room = Room({'name': 'grey', 'height': 20.0, 'lighting': {'lamps': []},
                 'baseboard': {'height': 0.0},
                 'walls': [{'from': [2.0, 20.0], 'to': [2.0, -20.0], 'texture': 'checker',
                            'seed': 0, 'scale': 0.001}]})
    cam = Camera(room, vignetting=0.4, exposure=None)
    img = cam.render(0.0, 0.0, 10.0, 0.0)
    albedo = cam.albedo(0.0, 0.0, 10.0, 0.0)[0]
    profile = img / albedo
    assert profile[0, 0] / profile[59:61, 79:81].mean() == pytest.approx(
        (1 - 0.4) / (1 - 0.4 * cam.vignette_r2[59:61, 79:81].mean()), rel=1e-3)
    assert Camera(room, exposure=120.0).render(0.0, 0.0, 10.0, 0.0).mean() == \
        pytest.approx(120.0, abs=0.5)


def test_depth_under_yaw_and_the_heading_distance():
    room = one_wall(3.0, 20.0, height=20.0)
    cam = Camera(room)
    yaw = math.radians(20)
    depth, what, _ = cam.depth(0.0, 0.0, 10.0, yaw)
    u = (np.arange(160) + 0.5 - 80) / FX
    # a ray of column c has direction (cos + u sin, sin - u cos): depth = 3 / (cos + u sin)
    assert np.allclose(depth[60], 3.0 / (math.cos(yaw) + u * math.sin(yaw)))
    assert room.distance_ahead(0.0, 0.0, yaw) == pytest.approx(3.0 / math.cos(yaw))


def test_ground_truth_time_to_impact_is_distance_over_speed():
    room = one_wall(3.0, 20.0)
    veh = Vehicle(room, VehicleConfig(speed=0.6, draft_deg_s=0.0), pose=(0.0, 0.0, 0.0))
    assert veh.time_to_impact() == pytest.approx(3.0 / 0.6)
    for _ in range(30):
        veh.step(0.0, 1 / 30)
    assert veh.state.x == pytest.approx(0.6)
    assert veh.time_to_impact() == pytest.approx((3.0 - 0.6) / 0.6)
    while not veh.collided():
        veh.step(0.0, 1 / 30)
    assert veh.room.clearance(veh.state.x, veh.state.y) < 0.14
    assert veh.state.x == pytest.approx(3.0 - 0.14, abs=0.6 / 30 + 1e-9)


def test_first_order_yaw_response():
    room = one_wall(100.0, 100.0)
    cfg = VehicleConfig(yaw_time_constant=0.3, max_yaw_rate_deg_s=90.0, draft_deg_s=0.0)
    veh = Vehicle(room, cfg, pose=(0.0, 0.0, 0.0))
    dt, steps = 0.01, 30                               # one time constant
    for _ in range(steps):
        veh.step(1.0, dt)
    assert veh.state.yaw_rate == pytest.approx(math.radians(90) * (1 - math.exp(-1)))
    veh2 = Vehicle(room, cfg, pose=(0.0, 0.0, 0.0))
    for _ in range(300):
        veh2.step(-0.8, dt)
    assert math.degrees(veh2.state.yaw_rate) == pytest.approx(-72.0, rel=1e-3)


def test_builtin_rooms_render_frames_of_the_camera_size():
    """Rendering speed is a figure of `make bench` (tools/bench/sim.py), not a test."""
    assert {'office', 'plain', 'bookshelf'} <= set(builtin_rooms())
    office = load_room('office')
    xs = office.segments[:, [0, 2]]
    ys = office.segments[:, [1, 3]]
    assert 5.5 <= xs.max() - xs.min() <= 6.5 and 6.5 <= ys.max() - ys.min() <= 7.5
    for name in ('office', 'plain', 'bookshelf'):
        room = load_room(name)
        img = Camera(room).render(*room.start_pose[:2], 1.2, 0.3)
        assert img.shape == (120, 160) and 0 <= img.min() and img.max() <= 255


def test_degradation_shifts_rows_and_is_seeded():
    img = np.tile(np.arange(160, dtype=np.float32), (120, 1))   # a horizontal ramp
    d1 = Degradation(1.0, seed=3, noise_sd=0.0, blur_sigma=0.0, flicker=0.0,
                     contrast_loss=0.0, line_blur=0.0, row_noise_sd=0.0, jpeg_quality=0)
    out = d1.apply(img, 0.0).astype(float)
    shift = (img - out)[:, 40:120].mean(axis=1)                # per-row sideways shift
    # the wing beat (12 Hz) during the read-out of 120 rows in 1/30 s: a sinusoid over rows
    w = 2 * math.pi * 12.0 / (120 * 30.0)
    basis = np.stack([np.sin(w * np.arange(120)), np.cos(w * np.arange(120))], 1)
    coef, *_ = np.linalg.lstsq(basis, shift, rcond=None)
    assert np.sqrt(np.mean((basis @ coef - shift) ** 2)) < 0.5
    assert 0.7 * 2.5 - 0.2 <= np.hypot(*coef) <= 1.3 * 2.5 + 0.2
    assert np.allclose(Degradation(0.0).apply(img, 0.0), np.round(img))
    a = Degradation(1.0, seed=9).apply(img, 0.5)
    b = Degradation(1.0, seed=9).apply(img, 0.5)
    assert np.array_equal(a, b)


def test_degradation_contrast_loss_and_line_noise_known_answers():
    img = np.tile(np.linspace(60, 200, 160, dtype=np.float32), (120, 1))
    quiet = {'shift_px': 0.0, 'noise_sd': 0.0, 'blur_sigma': 0.0, 'flicker': 0.0,
             'line_blur': 0.0, 'row_noise_sd': 0.0, 'jpeg_quality': 0}
    out = Degradation(1.0, contrast_loss=0.5, **quiet).apply(img, 0.0).astype(float)
    assert out == pytest.approx(np.round(130 + 0.5 * (img - 130)), abs=1.0)
    # half strength: half the loss
    out = Degradation(0.5, contrast_loss=0.5, **quiet).apply(img, 0.0).astype(float)
    assert out == pytest.approx(np.round(130 + 0.75 * (img - 130)), abs=1.0)
    flat = np.full((120, 160), 128.0, np.float32)
    rows = Degradation(1.0, contrast_loss=0.0, **{**quiet, 'row_noise_sd': 4.0}).apply(flat, 0)
    assert np.all(rows.std(axis=1) < 0.6)                    # one offset per row
    assert 3.0 < rows.mean(axis=1).std() < 5.0
    jpeg = Degradation(1.0, contrast_loss=0.0, **{**quiet, 'jpeg_quality': 30}).apply(img, 0)
    assert 0 < np.abs(jpeg - np.round(img)).mean() < 3.0     # compressed, nearly the same


def test_vehicle_end_of_mavlink():
    port = free_port()
    t = [0.0]
    link = VehicleLink(f'udpin:127.0.0.1:{port}', override_timeout=1.0, clock=lambda: t[0])
    gcs = Peer(f'udpout:127.0.0.1:{port}', system=255, component=190)
    other = Peer(f'udpout:127.0.0.1:{port}', system=254, component=190)

    def send(peer, ch4, target=1):
        peer.mav.rc_channels_override_send(target, 1, 65535, 65535, 65535, ch4,
                                           *([65535] * 14))
        time.sleep(0.05)
        link.poll()
    gcs.heartbeat()
    time.sleep(0.05)
    link.poll()
    assert link.rudder() == 0.0                              # the pilot flies straight
    send(gcs, 1100)
    assert link.rudder() == pytest.approx(-0.8)
    send(other, 1900)                                        # not the GCS id: refused
    assert link.rudder() == pytest.approx(-0.8) and link.rejected == 1
    send(gcs, 1900, target=7)                                # not addressed to us
    assert link.rudder() == pytest.approx(-0.8) and link.rejected == 2
    send(gcs, 65535)                                         # "ignore": unchanged
    assert link.rudder() == pytest.approx(-0.8)
    send(gcs, 0)                                             # release -> pilot
    assert link.rudder() == 0.0 and link.releases == 1
    send(gcs, 1750)
    assert link.rudder() == pytest.approx(0.5)
    t[0] += 1.01                                             # overrides stopped
    link.poll()
    assert link.rudder() == 0.0
    gcs.mav.manual_control_send(1, 32767, 32767, 32767, -600, 0)
    time.sleep(0.05)
    link.poll()
    assert link.rudder() == pytest.approx(-0.6)
    t[0] += 1.0
    link.poll()                                              # sends its heartbeat
    hb = gcs.wait_for(lambda m: m.get_type() == 'HEARTBEAT', 2)
    assert hb and (hb[1].get_srcSystem(), hb[1].type) == (1, 16)   # MAV_TYPE_FLAPPING_WING
    for p in (gcs, other):
        p.close()
    link.close()
    with pytest.raises(ValueError):
        VehicleLink('udpin:0.0.0.0:14550')


def test_lockstep_is_deterministic_and_the_rule_avoids_walls():
    cfg = FlightConfig(room='office', duration=20.0, seed=4, degradation=0.5)
    a, b = fly(cfg), fly(cfg)
    for k in a.rows:
        assert np.array_equal(a.rows[k], b.rows[k], equal_nan=True), k
    assert a.turns == b.turns and a.collisions == b.collisions
    released = fly(FlightConfig(room='office', duration=20.0, seed=4, cues='none'))
    assert len(released.collisions) >= 1 and not released.turns
    assert len(a.turns) >= 1
    s = a.summary()
    assert s['turns'] == len(a.turns) and s['flight_time_s'] == round(20.0 - 1 / 30, 2)


@pytest.mark.faults
def test_hostile_room_files_are_refused_with_a_reason(tmp_path):
    """Issue 12, row 1 for the room file: capped, parsed defensively, schema-checked."""
    import json
    import time
    from delfly_avoid.sim.world import RoomError
    good = json.load(open(os.path.join(os.path.dirname(__file__), '..', 'config', 'rooms',
                                       'office.json')))

    def variant(**changes):
        return json.dumps({**good, **changes})
    wall = good['walls'][0]
    cases = {
        'nested': '[' * 200000, 'not_json': 'walls!', 'list': '[1, 2]', 'empty': '{}',
        'nan_wall': variant(walls=[{**wall, 'from': [float('nan'), 0]}]),
        'far_wall': variant(walls=[{**wall, 'to': [1e300, 0]}]),
        'text_coord': variant(walls=[{**wall, 'from': ['a', 0]}]),
        'short_point': variant(walls=[{**wall, 'from': [0]}]),
        'many_walls': variant(walls=[wall] * 100000),
        'many_surfaces': variant(walls=[{**wall, 'seed': k} for k in range(100)]),
        'unknown_texture': variant(walls=[{**wall, 'texture': 'x' * 5000}]),
        # skimage.data holds download functions: a room never calls anything unlisted
        'download': variant(walls=[{**wall, 'texture': 'skimage:download_all'}]),
        'bool_seed': variant(walls=[{**wall, 'seed': True}]),
        'negative_box': variant(boxes=[{'center': [1, 1], 'size': [-1, 1]}]),
        'bad_start': variant(start={'pose': [0, 0]}), 'huge_height': variant(height=1e9),
    }
    for name, text in cases.items():
        path = tmp_path / f'{name}.json'
        path.write_text(text)
        with pytest.raises(RoomError) as e:
            load_room(str(path))
        assert len(str(e.value)) < 400, (name, str(e.value)[:500])
    big = tmp_path / 'big.json'                                  # 1 GB, sparse
    with open(big, 'wb') as f:
        f.truncate(1 << 30)
    t0 = time.perf_counter()
    with pytest.raises(RoomError, match='bytes'):
        load_room(str(big))
    assert time.perf_counter() - t0 < 1.0                        # refused unread
    ok = tmp_path / 'ok.json'
    ok.write_text(json.dumps(good))
    assert load_room(str(ok)).segments.shape == load_room('office').segments.shape


def test_the_engine_bench_times_flights_and_where_their_time_goes():
    from delfly_avoid.tools.bench import sim as bench_sim
    wall, flown = bench_sim.measure(bench_sim.ROOT, [('office', 1, 2.0, 'paper')], 1)
    assert flown == 2.0 and 0.0 < wall < 120.0
    shares, wall = bench_sim.stage_shares('office', 1, 2.0, 'adaptive')
    assert set(shares) == set(bench_sim.STAGES) | {'rest'}
    assert all(v >= 0.0 for v in shares.values())
    assert sum(shares.values()) == pytest.approx(1.0, abs=1e-9)
    # every stage that a flight must run took time: the camera, the cues, the controller
    for stage in ('render', 'degradation', 'appearance', 'optic flow', 'control', 'vehicle'):
        assert shares[stage] > 0.0, stage
    # the methods are the originals again once timed
    from delfly_avoid.sim.camera import Camera
    assert Camera.render.__name__ == 'render'


def test_the_distance_flown_leaves_the_relaunches_out():
    from delfly_avoid.sim.metrics import distance_flown
    t = np.arange(0, 60, 1 / 30)
    x = 0.6 * t                                   # 60 s at 0.6 m/s: 36 m
    assert distance_flown(x, np.zeros_like(x)) == pytest.approx(36.0 - 0.6 / 30, rel=1e-9)
    x2 = x.copy()
    x2[900:] -= 5.0                               # caught and launched again 5 m back
    assert distance_flown(x2, np.zeros_like(x)) == pytest.approx(36.0 - 2 * 0.6 / 30,
                                                                 rel=1e-9)


def test_circling_is_the_time_spent_within_a_metre_for_ten_seconds():
    from delfly_avoid.sim.metrics import circling_fraction
    t = np.arange(0, 60, 1 / 30)
    assert circling_fraction(t, 0.6 * t, 0 * t) == 0.0                  # straight on
    assert circling_fraction(t, 0 * t, 0 * t) == 1.0                    # held in place
    # 30 s round a circle of 0.5 m radius, then 30 s straight out at 0.6 m/s
    w = 0.6 / 0.5
    circle = t < 30
    x = np.where(circle, 0.5 * np.cos(w * t), 0.5 + 0.6 * (t - 30))
    y = np.where(circle, 0.5 * np.sin(w * t), 0.0)
    share = circling_fraction(t, x, y)
    assert 0.5 <= share <= 0.5 + 1.5 / 60, share      # the circle, and at most 1.5 s more
    # a circle of 1.5 m radius is flying round a room, not circling
    assert circling_fraction(t, 1.5 * np.cos(0.4 * t), 1.5 * np.sin(0.4 * t)) == 0.0
    assert circling_fraction(t[:200], 0 * t[:200], 0 * t[:200]) == 0.0  # under 10 s


def test_a_flights_measures_and_their_rates():
    from delfly_avoid.sim.metrics import rates
    f = fly(FlightConfig(room='office', duration=6.0, seed=4))
    m = f.measures()
    assert 0.5 * 6.0 * 0.6 < m['distance_m'] <= 6.0 * VehicleConfig().speed + 1e-9
    assert 0.0 <= m['circling_fraction'] <= 1.0
    s = {**f.summary(), **m}
    r = rates([s, {**s, 'collisions': s['collisions'] + 1}])
    assert r['m_per_collision'] == pytest.approx(2 * m['distance_m'] /
                                                 (2 * s['collisions'] + 1))
    assert 'm_per_collision' not in rates([f.summary()])     # the tables' rates as they were
