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
The two avoidance policies behind one synchroniser.

* The paper's policy gives, on recorded cue streams, the recorded fig. 6 decisions
  (test/data/paper_decisions.json), bit for bit.
* The synchroniser is tested once for both: every decision is one image's, whatever the
  order and loss of cues, and the adaptive policy's wait for an image's halves.
* The adaptive policy's known answers: oblique walls and a corner rendered by the
  simulator's camera, the bounds of a turn that lasts while detected, the chain window.
"""

import json
import math
import os
import random

from cue_streams import CONFIGS, deliveries, digest, replay
from delfly_avoid.base.spec import Param
from delfly_avoid.control import (ControlConfig, detect, Detection, HALF_CUES, Range,
                                  RudderController, SideRule)
from delfly_avoid.control.paper import PaperConfig
from delfly_avoid.vision.optic_flow import OpticFlow
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
RECORD = json.load(open(os.path.join(HERE, 'data', 'paper_decisions.json')))
# the adaptive policy set to turn exactly as fig. 6 does (on fig. 6's thresholds), every
# ingredient off: the tests switch on what they test, whatever the tuned defaults are
AS_PAPER = {'side_rule': 'right', 'turn_min_s': 1.5, 'turn_max_s': 1.5,
            'chain_window_s': 0.0, 'turn_command': 0.8, 'tau_max': PaperConfig.tau_max,
            'tau_sigma_max': PaperConfig.tau_sigma_max,
            'entropy_threshold': PaperConfig.entropy_threshold, 'yaw_rate_gate_deg_s': 12.0,
            'half.tau_max': 0.0,
            'half_appearance.entropy_threshold': 0.0, 'side_entropy_margin': 1.0,
            'side_tau_max': 100.0, 'side_margin': 0.0, 'side_memory_s': 0.0,
            'flow_lost.after_s': 0.0}


def paper(**kw):
    return ControlConfig.of('paper', **kw)


def adaptive(base=None, **kw):
    return ControlConfig.of('adaptive', **{**AS_PAPER, **kw}, **(base or {}))


def test_the_stream_is_the_recorded_one():
    assert digest(deliveries()) == RECORD['deliveries']


@pytest.mark.parametrize('name', sorted(CONFIGS))
def test_the_paper_policy_decides_as_fig_6_did_before_the_split(name):
    ctl = RudderController(paper(**CONFIGS[name]))
    decisions, events = replay(ctl, deliveries())
    rec = RECORD['streams'][name]
    assert events == rec['events'] and len(decisions) == rec['steps']
    assert digest(decisions) == rec['decisions']
    for counter in ('turns', 'gate_blocks', 'late_images', 'time_jumps', 'appearance_waits',
                    'appearance_given_up'):
        assert ctl.counters()[counter] == rec[counter], counter


@pytest.mark.parametrize('name', ['paper', 'lockstep'])
def test_the_adaptive_policy_set_as_the_paper_turns_as_the_paper(name):
    base = {k: v for k, v in CONFIGS[name].items() if k == 'appearance_rate_hz'}
    a = RudderController(paper(**base))
    b = RudderController(adaptive(base))
    da, ea = replay(a, deliveries())
    db, eb = replay(b, deliveries())
    # the adaptive events also say where the side came from and the halves (NaN here)
    extra = ('side_from', 'tau_left', 'tau_right', 'entropy_left', 'entropy_right')
    eb = [{k: v for k, v in e.items() if k not in extra} for e in eb]
    assert (da, ea) == (db, eb) and a.turns == b.turns > 20


def _images(n=2000, seed=7):
    rng = random.Random(seed)
    images = {}
    for k in range(n):
        t = k / 30
        images[t] = {'tau': rng.choice([0.5, 1.5, 3.0]), 'tau_sigma': rng.choice([1.0, 3.0]),
                     'yaw_rate': math.radians(rng.choice([0.0, 20.0])),
                     'entropy': rng.choice([1.0, 3.0]),
                     'sides': (rng.choice([0.8, 2.0, 5.0]), rng.choice([0.8, 2.0, 5.0]))}
    return images, rng


@pytest.mark.parametrize('cfg', [paper(tau_max=2.0, entropy_threshold=2.2,
                                       turn_durations=(0.2,)),
                                 adaptive(side_rule='away', turn_min_s=0.2,
                                          turn_max_s=0.2, tau_max=2.0,
                                          entropy_threshold=2.2)],
                         ids=['paper', 'adaptive'])
def test_reordered_and_dropped_cues_never_mix_images_under_either_policy(cfg):
    """2000 images' cues (and halves) shuffled and thinned; every decision is one image's."""
    images, rng = _images()
    arrivals = []
    for t, v in images.items():
        for kind, keep in (('flow', 0.8), ('entropy', 0.5), ('sides', 0.9)):
            if rng.random() < keep:
                arrivals.append((t + rng.uniform(0, 0.1), kind, t))
    arrivals.sort()
    ctl = RudderController(cfg)
    rule = ctl.policy.rule
    seen_entropy, decisions = [], 0
    for now, kind, t in arrivals:
        v = images[t]
        if kind == 'flow':
            ctl.update('flow', t, (v['tau'], v['tau_sigma'], v['yaw_rate']))
        elif kind == 'sides':
            ctl.update('flow_halves', t, tuple(v['sides']))
        else:
            ctl.update('appearance', t, (v['entropy'],))
            seen_entropy.append(t)
        d = ctl.step(now)
        if not d.detections:
            continue
        decisions += 1
        img = images[d.stamp]
        used = [s for s in seen_entropy if s <= d.stamp and d.stamp - s <= 0.5]
        entropy = images[max(used)]['entropy'] if used else math.nan
        assert d.detections == detect(rule, img['tau'], img['tau_sigma'], entropy)
        if d.event is not None:
            assert d.event.values['tau'] == img['tau']
            assert d.event.values['yaw_rate'] == img['yaw_rate']
            if cfg.controller == 'adaptive':     # the halves of that image, or none came
                halves = (d.event.values['tau_left'], d.event.values['tau_right'])
                assert halves == img['sides'] or all(math.isnan(h) for h in halves)
    assert decisions > 300 and ctl.turns > 100


def _sides_events(sides_first, stamps, wait=True):
    ctl = RudderController(adaptive(side_rule='away', turn_min_s=0.1, turn_max_s=0.1))
    # a first image without a wall: until halves have come once, none is waited for
    ctl.update('appearance', 0.5, (4.0,))
    ctl.update('flow', 0.5, (9.0, 0.5, 0.0))
    ctl.update('flow_halves', 0.5, (9.0, 9.0))
    assert ctl.step(0.5).event is None
    events = []
    for k, t in enumerate(stamps):
        left, right = (0.9, 3.0) if k % 2 else (3.0, 0.9)
        parts = [('flow_halves', (left, right)), ('flow', (1.0, 0.5, 0.0)),
                 ('appearance', (4.0,))]
        if not sides_first:
            parts = parts[1:] + parts[:1]
        for name, values in parts:
            ctl.update(name, t, values)
            d = ctl.step(t)
            if d.event is not None:
                events.append((d.event.stamp, d.event.direction))
    return events, ctl


def test_an_image_waits_for_its_halves_so_the_side_never_depends_on_arrival_order():
    stamps = [1.0 + k * 0.2 for k in range(40)]
    first, c1 = _sides_events(True, stamps)
    later, c2 = _sides_events(False, stamps)
    assert first == later and len(first) > 10
    # every turn goes away from the nearer half of its own image
    assert all(d == ('left' if round((s - 1.0) / 0.2) % 2 == 0 else 'right')
               for s, d in first)
    assert c1.sync.halves_waits == 0 and c2.sync.halves_waits >= len(first)


def test_halves_never_received_are_not_waited_for():
    """An optic_flow node that sends no halves: the adaptive policy decides without them."""
    ctl = RudderController(adaptive(side_rule='away'))
    ctl.update('appearance', 1.0, (4.0,))
    ctl.update('flow', 1.0, (1.0, 0.5, 0.0))
    d = ctl.step(1.0)
    assert d.event is not None and d.event.side_from == 'tie' and d.command == -0.8


# ----------------------------------------------------------------- adaptive known answers
def fly_straight(room_doc, x0=0.0, y0=0.0, yaw_deg=0.0, speed=0.6, seconds=6.0,
                 degradation=0.5, seed=3):
    """Render a straight flight at constant speed; return (frames, times, true tti)."""
    from delfly_avoid.sim.camera import Camera, Degradation
    from delfly_avoid.sim.world import Room
    room = Room(room_doc)
    cam, deg = Camera(room), Degradation(degradation, seed=seed)
    yaw = math.radians(yaw_deg)
    out = []
    for k in range(int(seconds * 30)):
        t = k / 30
        x, y = x0 + speed * t * math.cos(yaw), y0 + speed * t * math.sin(yaw)
        tti = room.distance_ahead(x, y, yaw) / speed
        if room.clearance(x, y) < 0.2:
            break
        out.append((deg.apply(cam.render(x, y, 1.2, yaw), t), t, tti))
    return out


def first_turn(frames, **kw):
    """Run the cues and the adaptive controller over frames; return the first event."""
    from delfly_avoid.vision.textons import (default_dictionary_path, TextonDictionary,
                                             TextonEntropy)
    flow = OpticFlow()
    tex = TextonEntropy(TextonDictionary.load(default_dictionary_path()), 100, seed=1)
    ctl = RudderController(adaptive(side_rule='away', side_tau_max=100.0, **kw))
    for gray, t, _ in frames:
        est = flow.update(gray, t)
        ctl.update('flow_halves', t, (est.tau_left, est.tau_right))
        ctl.update('flow', t, (est.tau, est.tau_sigma, est.yaw_rate))
        ctl.update('appearance_halves', t, tuple(tex.half_entropies(gray, 100)))
        ctl.update('appearance', t, (4.0,))
        d = ctl.step(t)
        if d.event is not None:
            return d
    return None


def wall(x1, y1, x2, y2, texture='noise', seed=5):
    return {'from': [x1, y1], 'to': [x2, y2], 'texture': texture, 'seed': seed, 'scale': 1.5}


ROOM = {'name': 'test', 'height': 2.6, 'floor': {'texture': 'carpet', 'seed': 1},
        'ceiling': {'texture': 'ceiling', 'seed': 2}}


@pytest.mark.parametrize('yaw_deg, turn', [(-30.0, 'right'), (30.0, 'left')])
def test_an_oblique_wall_nearer_on_one_side_turns_the_mav_away_from_it(yaw_deg, turn):
    """Heading 30 deg right of a wall's normal: its left part is nearer; the turn goes right."""
    room = {**ROOM, 'walls': [wall(3.0, -20.0, 3.0, 20.0)]}
    d = first_turn(fly_straight(room, yaw_deg=yaw_deg), tau_max=2.0)
    assert d is not None and d.event.direction == turn and d.event.side_from == 'halves'
    assert (d.command < 0) == (turn == 'right')
    left, right = d.event.values['tau_left'], d.event.values['tau_right']
    assert (left < right) == (turn == 'right')


@pytest.mark.parametrize('side', ['left', 'right'])
def test_in_a_corner_the_turn_goes_to_the_open_side(side):
    """
    A wall ahead that meets a wall close on one side; the other side stays open.

    The geometry of the halves, on the clean camera: with the DelFly degradation (0.5)
    the two halves' tau_OF differ by less than their noise here, and the side is right on
    4 of 12 seeded flights; clean, on 12 of 12.
    """
    s = 1 if side == 'left' else -1
    room = {**ROOM, 'walls': [wall(2.6, -6.0 * s, 2.6, 0.7 * s),          # ahead
                              wall(2.6, 0.7 * s, -3.0, 0.7 * s, seed=9)]}   # the closed side
    d = first_turn(fly_straight(room, degradation=0.0), tau_max=2.0)
    open_side = 'right' if side == 'left' else 'left'
    assert d is not None and d.event.direction == open_side, d.event.as_dict()


@pytest.mark.parametrize('side', ['left', 'right'])
def test_a_plain_surface_close_on_one_side_fires_and_turns_the_mav_away(side):
    """
    A plain cupboard face close up on one side gives optic flow nothing to track there.

    Its appearance half is plain while the other is not: the detection fires on it, and
    the turn goes to the other side.
    """
    s = 1 if side == 'left' else -1
    room = {**ROOM, 'walls': [wall(9.0, -6.0, 9.0, 6.0),                     # far ahead
                              wall(2.2, 0.45 * s, -3.0, 0.45 * s, texture='plain')]}
    # heading 12 deg toward the plain face: it closes in on that side only
    frames = fly_straight(room, yaw_deg=12.0 * s, seconds=4.0)
    d = first_turn(frames, **{'half_appearance.entropy_threshold': 2.4}, side_entropy_margin=0.8,
                   tau_max=0.1, entropy_threshold=0.0)     # the paper's rule stays quiet
    assert d is not None and 'half_appearance' in d.event.cues, d
    away = 'right' if side == 'left' else 'left'
    assert d.event.direction == away and d.event.side_from == 'appearance halves'
    plain = d.event.values['entropy_left' if side == 'left' else 'entropy_right']
    other = d.event.values['entropy_right' if side == 'left' else 'entropy_left']
    # a painted face close up: about 2 bits (a real one is never 0), the other half 3.3
    assert 1.0 < plain < 2.4 and other - plain > 0.8


@pytest.mark.parametrize('lost_s', [0.0, 0.1])
def test_a_cupboard_face_ahead_that_optic_flow_cannot_track_fires_when_the_flow_is_lost(lost_s):
    """
    Head-on at a wall of cupboard doors, the optic flow is lost long before it is reached.

    On the clean camera, from about 2 m on, too few of its corners are tracked for an
    estimate (tau_OF NaN). With flow_lost.after_s the turn starts there; without it, the (here
    quiet) paper rule never fires. (Through the DelFly degradation, 0.5, the sensor noise
    gives Lucas-Kanade enough to track all the way: the flow is lost on none of the frames.)
    """
    door = wall(4.0, -20.0, 4.0, 20.0, texture='cupboard', seed=16)
    frames = fly_straight({**ROOM, 'walls': [{**door, 'scale': 2.2}]}, seconds=7.0,
                          degradation=0.0)
    flow, lost = OpticFlow(), []
    for gray, t, tti in frames:
        if not math.isfinite(flow.update(gray, t).tau):
            lost.append(tti * 0.6)                        # m from the wall
    assert len(lost) > 30 and 1.3 < lost[1] < 2.3         # lost[0]: the first frame
    d = first_turn(frames, **{'flow_lost.after_s': lost_s}, tau_max=0.1, entropy_threshold=0.0)
    if lost_s == 0.0:
        assert d is None
    else:
        assert d is not None and d.event.cues == ['flow_lost'], d
        assert math.isnan(d.event.values['tau'])
        distance = 4.0 - 0.6 * d.event.stamp
        assert 1.2 < distance < lost[1]                   # 0.1 s after the flow was lost


def test_flow_lost_fires_only_after_a_run_of_images_without_an_estimate_this_long():
    ctl = RudderController(adaptive(**{'flow_lost.after_s': 0.1}, turn_min_s=0.2, turn_max_s=1.0,
                                    tau_max=0.1))
    taus = [9.0] + [math.nan] * 2 + [9.0] + [math.nan] * 3 + [math.nan] * 40
    events, commands = [], []
    for k, tau in enumerate(taus):                      # 30 images a second
        t = k / 30
        ctl.update('flow', t, (tau, 0.5 if tau == tau else math.nan, 0.0))
        ctl.update('appearance', t, (4.0,))
        d = ctl.step(t)
        commands.append(d.command)
        if d.event is not None:
            events.append((k, d.event.cues))
    # two images without (1/30 s) then an estimate: nothing; the run from image 4 on
    # reaches 0.1 s at image 7, and the turn goes on while it lasts, to its 1 s bound;
    # the image at its end starts none, the next one (the flow still lost) the next turn
    assert [k for k, c in enumerate(commands) if c != 0.0][0] == 7
    assert events[:2] == [(7, ['flow_lost']), (38, ['flow_lost'])]
    assert all(c != 0.0 for c in commands[7:37]) and commands[37] == 0.0


def test_both_halves_plain_is_a_wall_that_fills_the_view_not_a_side():
    ctl = RudderController(adaptive(**{'half_appearance.entropy_threshold': 0.6},
                                    side_entropy_margin=1.0))
    for t, halves in ((0.0, (0.2, 0.3)), (1.0, (0.2, 2.5))):
        ctl.update('appearance_halves', t, tuple(halves))
        ctl.update('appearance', t, (4.0,))
        ctl.update('flow', t, (9.0, 0.5, 0.0))
        d = ctl.step(t)
        ctl.step(t + 0.9)
    assert ctl.turns == 1 and d.event.cues == ['half_appearance']


def test_a_turn_that_lasts_while_detected_ends_by_its_bound_when_the_cue_never_clears():
    ctl = RudderController(adaptive(turn_min_s=0.5, turn_max_s=2.0, yaw_rate_gate_deg_s=12.0))
    ctl.update('appearance', 0.0, (4.0,))
    commands = []
    for t in np.arange(120) / 30:              # the wall never goes away, and the MAV yaws
        ctl.update('flow', t, (0.8, 0.3, math.radians(0.0 if t == 0.0 else 60.0)))
        ctl.update('appearance', t, (4.0,))
        d = ctl.step(t)
        commands.append((t, d.command, d.event is not None))
    turning = [t for t, c, _ in commands if c != 0.0]
    assert commands[0][2] and ctl.turns == 1           # one turn: the gate blocks a second
    assert turning[0] == 0.0 and turning[-1] == pytest.approx(2.0 - 1 / 30, abs=1e-6)
    assert ctl.policy.extended == 1 and ctl.gate_blocks > 30


def test_a_turn_ends_at_its_minimum_once_the_cue_clears():
    ctl = RudderController(adaptive(turn_min_s=0.5, turn_max_s=2.0))
    ends = []
    for t in np.arange(60) / 30:
        tau = 0.8 if t < 0.2 else 6.0           # the view clears 0.2 s into the turn
        ctl.update('flow', t, (tau, 0.3, 0.0))
        ctl.update('appearance', t, (4.0,))
        ends.append((t, ctl.step(t).command))
    last = max(t for t, c in ends if c != 0.0)
    assert last == pytest.approx(0.5 - 1 / 30, abs=1e-6) and ctl.policy.extended == 0


@pytest.mark.parametrize('clear, last', [(0.0, 0.5), (3.0, 1.2)])
def test_a_clear_threshold_keeps_the_turn_going_until_the_view_looks_open(clear, last):
    # TMG 2.0 at the start fires (threshold 2.2); it rises to 2.6 at 0.2 s, above the
    # detection threshold but below a clear one of 3.0, and to 3.4 at 1.2 s
    ctl = RudderController(adaptive(turn_min_s=0.5, turn_max_s=2.0, entropy_threshold=2.2,
                                    clear_entropy_threshold=clear))
    commands = []
    for t in np.arange(90) / 30:
        tmg = 2.0 if t < 0.2 else 2.6 if t < 1.2 - 1e-9 else 3.4
        ctl.update('flow', t, (9.0, 0.3, 0.0))
        ctl.update('appearance', t, (tmg,))
        commands.append((t, ctl.step(t).command))
    turning = [t for t, c in commands if c != 0.0]
    assert ctl.turns == 1 and turning[0] == 0.0
    assert turning[-1] == pytest.approx(last - 1 / 30, abs=1e-6)   # the image at the end
    assert ctl.policy.extended == (clear > 0)                       # is straight


def test_the_chain_window_lets_a_wall_still_ahead_start_the_next_turn_to_the_same_side():
    def run(chain):
        ctl = RudderController(adaptive(side_rule='away', turn_min_s=0.5,
                                        turn_max_s=0.5, chain_window_s=chain))
        events = []
        for t in np.arange(45) / 30:
            yaw = 0.0 if t == 0.0 else math.radians(50.0)
            sides = (0.9, 3.0) if t == 0.0 else (3.0, 0.9)   # the halves swap mid-turn
            ctl.update('flow_halves', t, tuple(sides))
            ctl.update('flow', t, (0.8, 0.3, yaw))
            ctl.update('appearance', t, (4.0,))
            d = ctl.step(t)
            if d.event is not None:
                events.append((round(t, 3), d.event.direction, d.event.side_from))
        return events
    assert run(0.0) == [(0.0, 'right', 'halves')]          # the yaw gate holds the second
    chained = run(0.3)
    assert chained[0] == (0.0, 'right', 'halves') and len(chained) >= 2
    assert all(e[1:] == ('right', 'chain') for e in chained[1:])


def test_a_turn_soon_after_the_last_keeps_its_side_within_the_memory():
    ctl = RudderController(adaptive(side_rule='away', turn_min_s=0.2, turn_max_s=0.2,
                                    side_memory_s=1.0))
    dirs = []
    for t, sides in ((0.0, (0.9, 3.0)), (0.5, (3.0, 0.9)), (2.0, (3.0, 0.9))):
        ctl.update('flow_halves', t, tuple(sides))
        ctl.update('flow', t, (0.8, 0.3, 0.0))
        ctl.update('appearance', t, (4.0,))
        d = ctl.step(t)
        dirs.append((d.event.direction, d.event.side_from))
        ctl.update('flow_halves', t + 0.3, (9.0, 9.0))           # a clear view: the 0.2 s turn
        ctl.update('flow', t + 0.3, (9.0, 0.3, 0.0))             # ends at this image
        ctl.update('appearance', t + 0.3, (4.0,))
        assert ctl.step(t + 0.3).command == 0.0
    assert dirs == [('right', 'halves'), ('right', 'kept'), ('left', 'halves')]


def test_adaptive_parameters_are_checked():
    for bad in ({'turn_min_s': 2.0, 'turn_max_s': 1.0}, {'turn_command': 0.0},
                {'side_rule': 'up'}):
        with pytest.raises(ValueError):
            RudderController(adaptive(**bad))
    with pytest.raises(ValueError):
        RudderController(ControlConfig(controller='random'))


def test_switching_the_controller_starts_the_new_policy_straight():
    ctl = RudderController(paper())
    ctl.update('appearance', 0.0, (0.1,))
    ctl.update('flow', 0.0, (1.0, 0.5, 0.0))
    assert ctl.step(0.0).state == 'turning'
    ctl.config = adaptive()
    assert ctl.step(0.1).state == 'straight' and type(ctl.policy).__name__ == 'AdaptivePolicy'
    assert np.isfinite(ctl.values['tau'])                   # the cues in hand stay


def _open_side(approach, seconds=2.0):
    """Fly a cue stream: ``approach(t)`` gives (tau_left, tau_right, H_left, H_right)."""
    ctl = RudderController(adaptive(side_rule='open', side_margin=0.05,
                                    **{'open.window_s': 0.5, 'open.entropy_weight': 0.5}))
    for t in np.arange(int(seconds * 30) + 1) / 30:
        tau_l, tau_r, h_l, h_r = approach(t)
        ctl.update('flow_halves', t, (tau_l, tau_r))
        ctl.update('appearance_halves', t, (h_l, h_r))
        near = t >= seconds                         # the wall ahead fires at the end
        ctl.update('flow', t, (1.0 if near else 9.0, 0.3, 0.0))
        ctl.update('appearance', t, (3.0,))
        d = ctl.step(t)
        if d.event is not None:
            return d.event.direction, d.event.side_from, d.event.values['side_evidence']
    return None


@pytest.mark.parametrize('wall_on, turn', [('left', 'right'), ('right', 'left')])
def test_open_turns_away_from_a_wall_that_has_been_nearer_on_one_side(wall_on, turn):
    def approach(t):
        near, far = 4.0 - t, 12.0                    # the side wall closes in
        taus = (near, far) if wall_on == 'left' else (far, near)
        return (*taus, 3.0, 3.0)
    direction, why, evidence = _open_side(approach)
    # the nearness difference 1/(4 - t) - 1/12 (0.42 1/s at t = 2 s), averaged with a
    # 0.5 s time constant: e^(-(2 - u)/0.5) / 0.5 du, integrated
    u = np.linspace(0.0, 2.0, 20001)
    weights = np.exp(-(2.0 - u) / 0.5) / 0.5
    expected = np.trapezoid((1 / (4.0 - u) - 1 / 12.0) * weights, u)
    assert (direction, why) == (turn, 'open')
    assert abs(evidence) == pytest.approx(expected, abs=0.01)


@pytest.mark.parametrize('plain_on, turn', [('left', 'right'), ('right', 'left')])
def test_open_turns_away_from_the_plainer_half_when_optic_flow_has_no_halves(plain_on, turn):
    def approach(t):
        h = (2.0, 3.2) if plain_on == 'left' else (3.2, 2.0)
        return (math.nan, math.nan, *h)
    direction, why, evidence = _open_side(approach)
    assert (direction, why) == (turn, 'open')
    # weight x 1.2 bits, reached to 1 - e^(-2 s / 0.5 s)
    assert abs(evidence) == pytest.approx(0.5 * 1.2 * (1 - math.exp(-4.0)), abs=0.005)


def test_open_keeps_the_last_side_when_nothing_tells_the_sides_apart():
    direction, why, evidence = _open_side(lambda t: (5.0, 5.0, 3.0, 3.0))
    assert (direction, why, evidence) == ('right', 'tie', 0.0)


class TowardsBrighter(SideRule):
    """A toy side rule: towards the image half of more texture (higher TMG), by a margin."""

    name = 'toy_brighter'
    summary = 'towards the half of more texture'
    params = (Param('margin', 0.5, 'Toy: TMG margin.', lo=0.0, hi=10.0, unit='bit'),
              Param('scale', 1.0, 'Toy: TMG scale.', lo=0.1, hi=10.0))
    space = {'margin': Range(0.0, 2.0), 'scale': Range(0.5, 2.0)}

    def __init__(self, cfg, own):
        super().__init__(cfg, own)
        self.seen = 0

    def observe(self, image):
        self.seen += 1

    def choose(self, image, last_sign):
        if self.own.scale * (image.entropy_left - image.entropy_right) > self.own.margin:
            return 1, 'toy'
        return None

    def values(self):
        return {'toy_seen': self.seen}

    def reset(self):
        self.seen = 0


class PlainBoth(Detection):
    """A toy detection: both image halves' TMG below a bound, each by its own margin."""

    name = 'toy_plain_both'
    summary = 'both halves plain'
    params = (Param('entropy_max', 0.0, 'Toy: both halves below this; 0 = off.', lo=0.0,
                    hi=32.0, unit='bit'),
              Param('margin', 0.0, 'Toy: ... by this.', lo=0.0, hi=10.0, unit='bit'))
    space = {'entropy_max': Range(0.0, 3.0), 'margin': Range(0.0, 1.0)}

    def needs(self):
        return frozenset(HALF_CUES) if self.own.entropy_max > 0 else frozenset()

    def fires(self, rule, image):
        bound = self.own.entropy_max - self.own.margin
        return max(image.entropy_left, image.entropy_right) < bound


@pytest.fixture
def toy_side_rule():
    from delfly_avoid.control import register_side_rule, unregister_side_rule
    register_side_rule(TowardsBrighter)
    yield TowardsBrighter
    unregister_side_rule(TowardsBrighter.name)


@pytest.fixture
def toy_detection():
    from delfly_avoid.control import register_detection, unregister_detection
    register_detection(PlainBoth)
    yield PlainBoth
    unregister_detection(PlainBoth.name)


def test_a_side_rule_is_one_class_registered(toy_side_rule):
    from delfly_avoid.control import SIDE_RULES
    assert SIDE_RULES['toy_brighter'] is TowardsBrighter
    cfg = adaptive(side_rule='toy_brighter', turn_min_s=0.2, turn_max_s=0.2)
    assert cfg.adaptive.check() is None           # the registry's names are the choices
    ctl = RudderController(cfg)
    events = []
    for k, (left, right) in enumerate(((3.0, 1.0), (3.0, 1.0), (1.0, 3.0))):
        t = float(k)
        ctl.update('flow_halves', t, (math.nan, math.nan))
        ctl.update('appearance_halves', t, (left, right))
        ctl.update('appearance', t, (0.5,))                 # plain: the appearance rule fires
        ctl.update('flow', t, (9.0, 0.5, 0.0))
        d = ctl.step(t)
        ctl.step(t + 0.5)                          # the 0.2 s turn ends
        if d.event is not None:
            events.append((d.event.direction, d.event.side_from, d.event.values['toy_seen']))
    # image 0: the rule's own choice; image 1 ends that turn (the image at a turn's end
    # starts none); image 2: the rule says nothing, so the policy's fall-back turns away
    # from the plainer appearance half; the rule saw every image decided
    assert events == [('left', 'toy', 1), ('right', 'appearance halves', 3)]
    # its own values reach it, under its name: a margin of 3 bit makes it choose nothing
    ctl = RudderController(adaptive(side_rule='toy_brighter', **{'toy_brighter.margin': 3.0}))
    assert ctl.policy.side_rule.own.margin == 3.0 and ctl.policy.side_rule.own.scale == 1.0
    with pytest.raises(ValueError, match='registered already'):
        from delfly_avoid.control import register_side_rule
        register_side_rule(TowardsBrighter)


def _appears_everywhere(name, rows, searched):
    """Check a plug-in's rows: on the node (with --help's text), in the YAML, the tuner's."""
    import yaml
    from delfly_avoid.base import params as P
    from delfly_avoid.tools import tuning, write_config
    node = {p.name: p for p in P.NODES['rudder_controller']}
    doc = yaml.safe_load(write_config.render())['/**/rudder_controller']['ros__parameters']
    for row in rows:
        full = f'adaptive.{name}.{row.name}'
        assert node[full].default == row.default and node[full].description == row.description
        assert doc['adaptive'][name][row.name] == row.default
    space = tuning.space('adaptive')
    assert {f'adaptive.{name}.{k}': r for k, r in searched.items()}.items() <= space.items()


def test_a_toy_side_rule_is_on_the_node_in_the_yaml_and_in_the_tuners_space(toy_side_rule):
    from delfly_avoid.base import params as P
    _appears_everywhere('toy_brighter', TowardsBrighter.params, TowardsBrighter.space)
    choice = P.spec('rudder_controller', 'adaptive.side_rule')
    assert 'toy_brighter' in choice.choices
    assert 'toy_brighter = towards the half of more texture' in choice.description
    from delfly_avoid.tools import tuning
    assert 'toy_brighter' in tuning.space('adaptive')['adaptive.side_rule'].choices


def test_a_toy_detection_is_one_class_registered_and_owns_its_rows(toy_detection):
    _appears_everywhere('toy_plain_both', PlainBoth.params, PlainBoth.space)
    ctl = RudderController(adaptive(**{'toy_plain_both.entropy_max': 2.0,
                                       'toy_plain_both.margin': 0.5}))
    assert ctl.policy.needs >= set(HALF_CUES)        # it waits for the halves it judges
    fired = []
    for k, (left, right) in enumerate(((1.6, 1.2), (1.4, 1.2), (1.6, 1.2))):
        t = float(k)
        ctl.update('flow_halves', t, (math.nan, math.nan))
        ctl.update('appearance_halves', t, (left, right))
        ctl.update('appearance', t, (4.0,))                 # fig. 6's rule does not fire
        ctl.update('flow', t, (9.0, 0.5, 0.0))
        d = ctl.step(t)
        fired.append(list(d.detections or ()))
        ctl.step(t + 2.0)                            # any turn is over
    # both halves below 2.0 - 0.5 = 1.5 bit at image 1 only; it fires under its own name
    assert fired == [[], ['toy_plain_both'], []]


def test_an_unknown_side_rule_is_refused_with_the_names():
    reason = adaptive(side_rule='nowhere').adaptive.check()
    assert 'away' in reason and 'memory' in reason and 'nowhere' in reason


def test_the_weave_moves_the_rudder_in_straight_flight_and_never_in_a_turn():
    """Active looking: A sin(2 pi t / T) from the last turn's end; turns stay as they were."""
    ctl = RudderController(adaptive(turn_min_s=0.5, turn_max_s=0.5, weave_command=0.3,
                                    weave_period_s=2.0, yaw_rate_gate_deg_s=90.0))
    out = []
    for t in np.arange(150) / 30:
        tau = 0.8 if 1.0 <= t < 1.1 else 6.0       # a wall at 1 s: one turn of 0.5 s
        ctl.update('flow', t, (tau, 0.3, 0.0))
        ctl.update('appearance', t, (4.0,))
        d = ctl.step(t)
        out.append((t, d.command, d.state))
    straight = [(t, c) for t, c, s in out if s == 'straight']
    turning = [c for _, c, s in out if s == 'turning']
    assert ctl.turns == 1 and len(turning) == 15 and all(abs(c) == 0.8 for c in turning)
    end = max(t for t, _, s in out if s == 'turning') + 1 / 30
    for t, c in straight:
        since = t if t < 1.0 else t - end
        assert c == pytest.approx(0.3 * math.sin(2 * math.pi * since / 2.0), abs=1e-9)
    assert max(abs(c) for _, c in straight) == pytest.approx(0.3, abs=0.01)
    # off (the default): straight flight is the rudder centred
    ctl = RudderController(adaptive())
    ctl.update('flow', 0.0, (6.0, 0.3, 0.0))
    ctl.update('appearance', 0.0, (4.0,))
    assert ctl.step(0.0).command == 0.0


def test_the_old_names_of_the_adaptive_rows_are_taken_for_one_release():
    from delfly_avoid.base import params as P
    from delfly_avoid.control.adaptive import old_names
    from delfly_avoid.tools.cli import controller_settings
    renamed = old_names()
    assert renamed['turn_direction'] == 'side_rule'
    assert renamed['memory_s'] == 'memory.keep_s' and renamed['map_moving'] == 'map.moving'
    assert renamed['detector_file'] == 'learned.file'
    assert renamed['flow_lost_s'] == 'flow_lost.after_s'
    rows = {p.name for p in P.NODES['rudder_controller']}
    assert {f'adaptive.{new}' for new in renamed.values()} <= rows
    with pytest.warns(FutureWarning, match='adaptive.memory_s is now adaptive.memory.keep_s'):
        cfg = ControlConfig.from_params({'adaptive.memory_s': 6.0})
    assert cfg.adaptive.plugins['memory'].keep_s == 6.0
    with pytest.warns(FutureWarning, match='adaptive.map_moving is now adaptive.map.moving'):
        got = controller_settings(['adaptive.map_moving=true'])
    with pytest.warns(FutureWarning, match='adaptive.turn_direction is now adaptive.side_rule'):
        got.update(controller_settings(['adaptive.turn_direction=map']))
    assert got == {'adaptive.map.moving': True, 'adaptive.side_rule': 'map'}
    with pytest.raises(KeyError, match='no plug-in'):
        ControlConfig.from_params({'adaptive.nowhere.x': 1.0})
