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

"""Optic-flow accuracy against rendered approaches whose time-to-impact is known exactly."""

import math

from delfly_avoid.sim.sequences import wall_approach
from delfly_avoid.vision.flow_geometry import fit_foe
from delfly_avoid.vision.optic_flow import FlowConfig, OpticFlow
import numpy as np
import pytest

# 'DelFly' = noise, blur, flicker and the line-by-line deformation of paper fig. 2, at
# full strength, on a plainer sensor model (noise 5, no contrast loss, no JPEG): the
# floors of the estimator itself; 'noise+blur' = the same without the deformation
# (rows not shifted); 'camera' = the flights' DelFly camera (the default degradation at
# the flights' strength 0.5: contrast loss, more noise, line blur, JPEG as well).
LEGACY_SENSOR = {'noise_sd': 5.0, 'contrast_loss': 0.0, 'line_blur': 0.0, 'jpeg_quality': 0}
CONDITIONS = {
    'clean': {'degradation': 0.0},
    'noise+blur': {'degradation': 1.0, 'shift_px': 0.0, **LEGACY_SENSOR},
    'DelFly': {'degradation': 1.0, **LEGACY_SENSOR},
    'camera': {'degradation': 0.5},
}
_cache = {}


def run(condition, yaw_deg_s=0.0, speed=1.0, model='row_corrected', seed=0):
    key = (condition, yaw_deg_s, speed, model, seed)
    if key not in _cache:
        s = wall_approach(yaw_rate_deg_s=yaw_deg_s, speed=speed, seed=seed,
                          **CONDITIONS[condition])
        of = OpticFlow(FlowConfig(flow_model=model))
        est = [of.update(f, t) for f, t in zip(s['frames'], s['t'])]
        _cache[key] = (np.array(s['tau']), np.array([e.tau for e in est]),
                       np.array(s['yaw_rate']), np.array([e.yaw_rate for e in est]),
                       np.array([e.tau_sigma for e in est]))
    return _cache[key]


def errors(condition, yaw_deg_s=0.0, **kw):
    tau, est, yaw, yaw_est, sigma = run(condition, yaw_deg_s, **kw)
    sel = (np.abs(tau) >= 0.5) & (np.abs(tau) <= 3.0)
    valid = sel & np.isfinite(est)
    rel = np.abs(est[valid] - tau[valid]) / np.abs(tau[valid])
    yaw_err = np.degrees(np.abs(yaw_est - yaw))
    return (float(np.median(rel)), float(np.nanmedian(yaw_err)), valid.sum() / sel.sum(),
            float(np.nanmedian(sigma[valid])))


def test_error_table(capsys):
    """Print the accuracy table that the README quotes (and check its floors)."""
    lines = [f'{"condition":<11}{"yaw deg/s":>10}{"tau err med":>12}{"yaw err":>9}'
             f'{"valid":>7}{"sigma med":>10}   model']
    table = {}
    for model in ('row_corrected', 'raw'):
        for cond in CONDITIONS:
            for yaw in (0.0, 10.0, 20.0, 30.0):
                e, ye, ok, sg = table[cond, yaw, model] = errors(cond, yaw, model=model)
                lines.append(f'{cond:<11}{yaw:>10.0f}{100 * e:>11.1f}%{ye:>9.2f}{ok:>7.2f}'
                             f'{sg:>10.2f}   {model}')
    with capsys.disabled():
        print('\noptic flow, tau in [0.5, 3] s, median relative error of tau_OF:')
        print('\n'.join(lines))
    # the floors of the default model in every condition and at every yaw rate ...
    for (cond, yaw, model), (e, ye, ok, _sg) in table.items():
        if model == 'row_corrected':
            assert e <= (0.10 if cond == 'clean' else 0.25) and ok >= 0.8, (cond, yaw, e, ok)
            # the wing-beat wobble of the DelFly's read-out: about 1 deg/s at every yaw rate
            assert ye <= (2.0 if cond in ('DelFly', 'camera') else 1.0), (cond, yaw, ye)
    # ... and why it is the default: on DelFly frames the paper's plain fit is far worse
    for yaw in (0.0, 10.0, 20.0, 30.0):
        paper, ours = table['DelFly', yaw, 'raw'][0], table['DelFly', yaw, 'row_corrected'][0]
        assert paper > 3 * ours, (yaw, paper, ours)


def test_clean_approach_within_10_percent():
    e, _, valid, _ = errors('clean')
    assert e <= 0.10 and valid > 0.9


@pytest.mark.parametrize('condition', ['noise+blur', 'DelFly', 'camera'])
def test_degraded_approach_within_25_percent(condition):
    e, _, valid, _ = errors(condition)
    assert e <= 0.25 and valid > 0.8


@pytest.mark.parametrize('yaw', [10.0, 20.0, 30.0])
@pytest.mark.parametrize('condition', ['clean', 'noise+blur', 'DelFly', 'camera'])
def test_with_constant_yaw_tau_within_25_percent(condition, yaw):
    e, _, valid, _ = errors(condition, yaw)
    assert e <= 0.25 and valid > 0.8


@pytest.mark.parametrize('yaw', [0.0, 10.0, 20.0, 30.0])
@pytest.mark.parametrize('condition', ['clean', 'noise+blur'])
def test_yaw_rate_within_1_deg_s(condition, yaw):
    _, yaw_err, _, _ = errors(condition, yaw)
    assert yaw_err <= 1.0


def test_yaw_sign_follows_rep103():
    _, _, yaw, yaw_est, _ = run('clean', 20.0)
    assert np.nanmedian(yaw_est) > 0 and yaw[0] > 0          # turning left = positive
    _, _, _, yaw_right, _ = run('clean', -20.0)
    assert np.nanmedian(yaw_right) < 0


def test_receding_camera_gives_negative_tau():
    tau, est, _, _, _ = run('clean', speed=-1.0)
    assert np.all(tau < 0)
    ok = np.isfinite(est)
    assert ok.mean() > 0.9 and np.all(est[ok] < 0)
    assert np.median(np.abs(est[ok] - tau[ok]) / np.abs(tau[ok])) < 0.1


def test_foe_least_squares_exact():
    rng = np.random.default_rng(0)
    e = np.array([97.0, 41.0])
    p0 = rng.uniform(0, 160, (50, 2))
    p1 = e + (p0 - e) * 1.05
    est, res = fit_foe(p0, p1)
    assert np.allclose(est, e) and np.allclose(res, 0, atol=1e-9)
    assert fit_foe(p0, p0 + [1.0, 0.0])[0] is None          # parallel lines: no FoE


def test_tau_from_synthetic_vectors_is_exact():
    """Points expanding about the image centre by Z_t / Z_t+1 give tau = Z_t+1 / speed."""
    of = OpticFlow()
    rng = np.random.default_rng(1)
    p0 = rng.uniform(5, 155, (80, 2))
    c = np.array([79.5, 59.5])
    z0, z1, dt = 2.0, 2.0 - 1.0 / 30, 1.0 / 30
    p1 = c + (p0 - c) * z0 / z1
    for model in ('row_corrected', 'raw'):
        of.config.flow_model = model
        est = of.estimate(p0, p1, dt)
        assert est.tau == pytest.approx(z1 / 1.0, rel=1e-9)
        assert est.tau_sigma == pytest.approx(0.0, abs=1e-6)
        if model == 'raw':     # psi_dot = median f_x / W * FOV_h / dt: biased by expansion
            paper = np.median(p1[:, 0] - p0[:, 0]) / 160 * math.radians(61.3) / dt
            assert est.yaw_rate == pytest.approx(paper, rel=1e-12) and est.yaw_rate != 0
        else:                  # the row field removes expansion first: no yaw
            assert est.yaw_rate == pytest.approx(0.0, abs=1e-9)


def test_too_few_vectors_and_blank_frames_give_nan():
    of = OpticFlow()
    blank = np.full((120, 160), 128, np.uint8)
    assert math.isnan(of.update(blank, 0.0).tau)
    est = of.update(blank, 1 / 30)
    assert math.isnan(est.tau) and math.isnan(est.yaw_rate) and est.reason
    est = of.estimate(np.zeros((3, 2)), np.ones((3, 2)), 1 / 30)
    assert math.isnan(est.tau) and 'only 3' in est.reason


def test_frame_interval_comes_from_the_stamps():
    s = wall_approach(tau_start=2.0, tau_end=1.0)
    a, b = OpticFlow(), OpticFlow()
    ea = [a.update(f, t) for f, t in zip(s['frames'], s['t'])]
    eb = [b.update(f, 2 * t) for f, t in zip(s['frames'], s['t'])]       # stamps 2x apart
    ta = np.array([e.tau for e in ea[1:]])
    tb = np.array([e.tau for e in eb[1:]])
    assert np.allclose(tb, 2 * ta)
    c = OpticFlow()                                         # equal stamps: nominal 30 Hz
    ec = [c.update(f, 5.0) for f in s['frames']]
    assert np.allclose([e.tau for e in ec[1:]], ta)


def test_time_jump_back_restarts_tracking():
    s = wall_approach(tau_start=2.0, tau_end=1.5)
    of = OpticFlow()
    for f, t in zip(s['frames'], s['t']):
        of.update(f, t)
    est = of.update(s['frames'][0], 0.0)
    assert math.isnan(est.tau) and 'jumped back' in est.reason
    est = of.update(s['frames'][1], s['t'][1])
    assert est.valid and abs(est.tau - s['tau'][1]) / s['tau'][1] < 0.1


@pytest.mark.parametrize('seed', [0, 1])
def test_a_flickering_gain_is_not_an_expansion(seed):
    """
    A plain painted wall 3.6-1.8 m ahead (true tau 6-3 s), DelFly degradation 0.5.

    No frame may give the rule's 0 <= tau_OF < 2 s with sigma_OF < 2 s. Without the gain
    matching, Lucas-Kanade reads the flicker as motion along the wall's smooth shading: a
    consistent false expansion (tau_OF about 0.1-0.3 s), the plain room's false turns.
    """
    from delfly_avoid.vision.flow_geometry import match_brightness
    s = wall_approach(tau_start=6.0, tau_end=3.0, speed=0.6, texture='plain', scale=2.5,
                      seed=seed, degradation=0.5)
    a, b = s['frames'][0], s['frames'][1]
    assert abs(float(match_brightness(b, a).mean()) - float(a.mean())) < 0.5

    def fires(compensate):
        of = OpticFlow(FlowConfig(brightness_compensation=compensate))
        est = [of.update(f, t) for f, t in zip(s['frames'], s['t'])]
        return sum(1 for e in est if 0 <= e.tau < 2.0 and e.tau_sigma < 2.0), est

    fired, est = fires(True)
    assert fired == 0
    assert np.mean([math.isfinite(e.tau) for e in est]) > 0.9
    assert fires(False)[0] >= 3


def test_tau_of_holds_at_the_frame_rates_a_real_link_gives():
    """5-30 fps and dropped frames: the core compares frames on their stamps."""
    from delfly_avoid.tools.bench.flow_rates import tau_errors
    err = {fps: np.median(tau_errors(fps, seeds=2)) for fps in (30.0, 10.0, 5.0)}
    dropped = np.median(tau_errors(30.0, seeds=2, drop=1 / 3))
    assert err[10.0] <= 1.5 * err[30.0], err          # 10 fps within 1.5x of 30 fps
    assert max(err.values()) < 0.05 and dropped < 0.05, (err, dropped)
    # on a nominal 30 Hz clock instead of the stamps, 10 fps would read tau a third of
    # the truth: an error of about 0.67, not a few percent


def test_the_old_name_of_the_raw_flow_model_warns_and_flies_the_same():
    with pytest.warns(FutureWarning, match="'paper' is now 'raw'"):
        old = FlowConfig(flow_model='paper')
    assert old == FlowConfig(flow_model='raw')


def test_the_column_profile_of_a_rendered_oblique_wall_is_nearer_on_its_near_side():
    """A wall nearer on the left: each column's tau within 10 % of its true depth / speed."""
    from delfly_avoid.vision.lens import column_bearings
    from delfly_avoid.sim.camera import Camera
    from delfly_avoid.sim.world import Room
    a, b = np.array([1.6, 3.0]), np.array([4.4, -3.0])            # from front-left to right
    room = Room({'name': 'oblique', 'height': 2.6, 'lighting': {'lamps': []},
                 'walls': [{'from': a.tolist(), 'to': b.tolist(), 'texture': 'noise',
                            'seed': 1, 'scale': 1.0}]})
    cam, of, dt = Camera(room), OpticFlow(), 1.0 / 30
    for k in range(12):                                           # straight ahead at 1 m/s
        est = of.update(cam.render(k * dt, 0.0, 1.2, 0.0), k * dt)
    x = 11 * dt
    truth = []
    for bearing in column_bearings(5)[::-1]:                      # left to right
        d = np.array([math.cos(bearing), math.sin(bearing)])
        t, _ = np.linalg.solve(np.array([d, a - b]).T, a - np.array([x, 0.0]))
        truth.append(t * math.cos(bearing) / 1.0)                 # depth along the axis / v
    assert est.tau_columns == pytest.approx(truth, rel=0.10)
    assert np.all(np.diff(est.tau_columns) > 0)                  # nearer to the left
    assert est.column_vectors.sum() <= est.vectors and est.column_vectors.min() >= 3


def test_two_columns_are_the_halves():
    from delfly_avoid.vision.flow_geometry import column_taus, half_taus
    rng = np.random.default_rng(4)
    x, rates = rng.uniform(0, 160, 200), rng.normal(0.5, 0.2, 200)
    taus, counts = column_taus(x, rates, 160, 2)
    assert tuple(taus) == half_taus(x, rates, 160)
    assert counts.tolist() == [int((x < 80).sum()), int((x >= 80).sum())]


def test_the_dense_tracker_of_the_probe_measures_a_clean_approach_within_10_percent():
    """bench.flow_settings' 'dis' (DIS at half resolution): tau_OF on a clean approach."""
    s = wall_approach(degradation=0.0)
    tau = np.array(s['tau'])
    for fb in (1.0, 1e3):            # with and without the backward check
        of = OpticFlow(FlowConfig(tracker='dis', fb_threshold=fb))
        est = np.array([of.update(f, t).tau for f, t in zip(s['frames'], s['t'])])
        sel = (tau >= 0.5) & (tau <= 3.0) & np.isfinite(est)
        assert sel.sum() > 0.9 * ((tau >= 0.5) & (tau <= 3.0)).sum()
        assert np.median(np.abs(est[sel] - tau[sel]) / tau[sel]) < 0.10


@pytest.mark.parametrize('lens', ['delfly', 'wide'])
def test_tau_fov_takes_tau_of_from_the_centre_of_the_view_only(lens):
    """
    Known answer: points within +-12 deg of the axis are 4 s away, those beyond 1 s.

    Each point expands about the centre (a pinhole image of the same centre focal length
    for the wide lens) at its own tau; with tau_fov_deg 24 tau_OF is the centre's 4 s, with
    0 (the whole image) it is pulled towards the periphery's 1 s. The halves take every
    vector either way.
    """
    from delfly_avoid.vision.lens import camera_lens, LENSES
    lensobj = camera_lens(lens)
    rng = np.random.default_rng(3)
    dt = 1 / 30
    half = rng.uniform(0.02, 0.95, 100) * LENSES[lens]['fov_horizontal_deg'] / 2
    bearing = np.radians(np.concatenate([half, -half]))    # symmetric: no yaw
    elev = np.tile(rng.uniform(-0.3, 0.3, 100), 2)
    near = np.abs(bearing) > np.radians(12)
    tau = np.where(near, 1.0, 4.0)
    u0, v0 = np.tan(bearing), elev
    u1, v1 = u0 * (1 + dt / tau), v0 * (1 + dt / tau)
    p0 = np.stack(lensobj.project(u0, v0), 1)
    p1 = np.stack(lensobj.project(u1, v1), 1)
    out = {}
    for fov in (0.0, 24.0):
        of = OpticFlow(FlowConfig(**{**LENSES[lens], 'flow_model': 'raw', 'tau_fov_deg': fov}))
        out[fov] = est = of.estimate(p0, p1, dt)
        assert est.valid, est.reason
    centre = out[24.0]
    assert centre.tau == pytest.approx(4.0, rel=0.02)
    assert out[0.0].tau < 2.5 and out[0.0].tau_sigma > centre.tau_sigma
    assert centre.tau_left == out[0.0].tau_left and centre.tau_right == out[0.0].tau_right
