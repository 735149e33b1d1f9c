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

"""The fig. 6 state machine with a fake clock."""

from functools import partial
import math

from delfly_avoid.control import ControlConfig, detect, LITERAL, RudderController, Rule
import pytest

NAN = math.nan
SAFE = {'tau': 5.0, 'tau_sigma': 0.5, 'yaw_rate': 0.0, 'entropy': 4.0}
# the rule with the paper's literal thresholds (the shipped entropy default is calibrated)
PAPER = {k: LITERAL[k] for k in ('tau_max', 'tau_sigma_max', 'entropy_threshold')}
paper_config = partial(ControlConfig.of, 'paper')


def feed(ctl, t, **values):
    """Deliver one image taken at t (all its cues), then decide at t."""
    v = dict(SAFE, **values)
    ctl.update('flow', t, (v['tau'], v['tau_sigma'], v['yaw_rate']))
    ctl.update('appearance', t, (v['entropy'],))
    return ctl.step(t)


@pytest.mark.parametrize('tau, sigma, entropy, fired', [
    (1.0, 1.0, 4.0, ['optic_flow']),
    (0.0, 1.0, 4.0, ['optic_flow']),            # tau_OF >= 0 includes 0
    (-0.5, 1.0, 4.0, []),                       # receding
    (1.99, 1.99, 4.0, ['optic_flow']),
    (2.0, 1.0, 4.0, []),                        # strict < tau_max
    (1.0, 2.0, 4.0, []),                        # strict < tau_sigma_max
    (1.0, 3.0, 4.0, []),                        # uncertain flow is not trusted
    (5.0, 1.0, 2.19, ['appearance']),
    (5.0, 1.0, 2.2, []),
    (1.0, 1.0, 1.0, ['optic_flow', 'appearance']),
    (NAN, NAN, 4.0, []), (NAN, 1.0, 4.0, []), (1.0, NAN, 4.0, []), (5.0, 1.0, NAN, []),
])
def test_detection_rule(tau, sigma, entropy, fired):
    rule = Rule.of(ControlConfig(), paper_config(**PAPER).paper)
    assert detect(rule, tau, sigma, entropy) == fired


def test_full_turn_runs_to_the_end_without_retrigger():
    ctl = RudderController(paper_config(**PAPER))
    assert feed(ctl, 0.0).command == 0.0
    d = feed(ctl, 1.0, entropy=1.0)
    assert d.command == -0.8 and d.state == 'turning' and d.event.cues == ['appearance']
    t = 1.0
    while t < 2.45:                                      # obstacle cues all through the turn
        t += 1 / 30
        d = feed(ctl, t, entropy=1.0, tau=0.5, tau_sigma=0.1)
        assert d.event is None and d.command == -0.8
    assert ctl.turns == 1
    d = feed(ctl, 2.5 + 1e-6)                            # turn over, clear view: straight
    assert d.command == 0.0 and d.state == 'straight'
    d = feed(ctl, 2.6, entropy=1.0)                      # a new detection: a new turn
    assert d.event is not None and ctl.turns == 2


def test_turn_ends_exactly_after_its_duration():
    ctl = RudderController(paper_config(**PAPER, input_timeout=10.0))
    feed(ctl, 10.0, tau=1.0, tau_sigma=0.5)
    assert ctl.step(11.499).command == -0.8
    d = ctl.step(11.5)           # over; the image of 10.0 s is not decided twice
    assert (d.command, d.state, d.event) == (0.0, 'straight', None)
    d = feed(ctl, 11.52, tau=1.0, tau_sigma=0.5)      # the next image still fires: a turn
    assert d.event is not None and d.command == -0.8 and ctl.turns == 2
    ctl.update('flow', 13.01, (1.0, 0.5, 0.0))     # an image in the turn's last instant ...
    assert ctl.step(13.01).command == -0.8
    d = ctl.step(13.03)                       # ... is not decided once the turn is over
    assert (d.command, d.event, ctl.turns) == (0.0, None, 2)
    d = feed(ctl, 13.05, tau=5.0)
    assert (d.command, d.state, d.stamp) == (0.0, 'straight', 13.05)
    ctl.update('flow', 14.6, (1.0, 0.5, 0.0))      # a clock that lags the image it decides:
    d = ctl.step(14.55)                       # the turn starts at the image's stamp
    assert d.event.t == 14.6 and ctl.step(16.1 - 1e-3).command == -0.8
    assert ctl.step(16.1).command == 0.0


def test_yaw_gate_blocks_and_then_allows():
    ctl = RudderController(paper_config(**PAPER))
    d = feed(ctl, 0.0, entropy=1.0, yaw_rate=math.radians(15.0))
    assert d.command == 0.0 and d.blocked_by_gate and d.event is None
    d = feed(ctl, 0.1, entropy=1.0, yaw_rate=math.radians(-12.0))     # |yaw| >= gate
    assert d.blocked_by_gate
    d = feed(ctl, 0.2, entropy=1.0, yaw_rate=math.radians(-11.9))
    assert d.event is not None and d.command == -0.8
    assert ctl.gate_blocks == 2


def test_unknown_yaw_does_not_block():
    ctl = RudderController(paper_config(**PAPER))
    assert feed(ctl, 0.0, entropy=1.0, yaw_rate=NAN).event is not None


@pytest.mark.parametrize('use_of, use_app, values, turns', [
    (True, False, {'entropy': 1.0}, False),
    (True, False, {'tau': 1.0}, True),
    (False, True, {'tau': 1.0}, False),
    (False, True, {'entropy': 1.0}, True),
])
def test_single_cue_modes(use_of, use_app, values, turns):
    ctl = RudderController(paper_config(**PAPER, use_optic_flow=use_of,
                                        use_appearance=use_app))
    assert (feed(ctl, 0.0, **values).event is not None) == turns


def test_appearance_only_needs_no_optic_flow_topics():
    ctl = RudderController(paper_config(**PAPER, use_optic_flow=False))
    ctl.update('appearance', 0.0, (1.0,))
    d = ctl.step(0.0)
    assert d.command == -0.8 and math.isnan(d.event.values['tau'])
    assert d.event.stamp == 0.0


def test_nan_cues_never_trigger():
    ctl = RudderController(paper_config(**PAPER))
    for k in range(100):
        d = feed(ctl, k / 30, tau=NAN, tau_sigma=NAN, entropy=NAN, yaw_rate=NAN)
        assert d.command == 0.0 and d.event is None


def test_stale_inputs_stop_commands_and_abort_the_turn():
    ctl = RudderController(paper_config(**PAPER))
    assert ctl.step(0.0).command is None                 # nothing received yet
    feed(ctl, 0.0, entropy=1.0)                          # turn starts at 0
    assert ctl.step(0.5).command == -0.8                 # 0.5 s: still fresh
    d = ctl.step(0.51)
    assert d.command is None and d.state == 'stale' and set(d.stale) == {
        'optic_flow', 'appearance'}
    ctl.update('appearance', 0.6, (4.0,))                         # one cue back is not enough
    assert ctl.step(0.6).command is None
    d = feed(ctl, 0.7)
    assert d.command == 0.0 and d.state == 'straight'    # the aborted turn is not resumed
    ctl2 = RudderController(paper_config(**PAPER, use_optic_flow=False))
    ctl2.update('appearance', 0.0, (4.0,))
    ctl2.update('flow', -10.0, (1.0, 0.5, 0.0))               # stale but not required
    assert ctl2.step(0.1).command == 0.0


def test_sequence_parameter_and_validation():
    cfg = paper_config(turn_commands=(-1.0, 0.5, 0.0), turn_durations=(0.5, 0.25, 0.25),
                       input_timeout=10.0)
    ctl = RudderController(cfg)
    feed(ctl, 0.0, tau=1.0, tau_sigma=0.1)
    ctl.update('flow', 0.05, (5.0, 0.5, 0.0))
    assert [ctl.step(t).command for t in (0.1, 0.6, 0.8, 1.01)] == [-1.0, 0.5, 0.0, 0.0]
    assert ctl.state == 'straight'
    for bad in ({'turn_commands': (-0.8,), 'turn_durations': (1.0, 1.0)},
                {'turn_commands': (-1.5,)}, {'turn_durations': (0.0,)},
                {'use_optic_flow': False, 'use_appearance': False}):
        with pytest.raises(ValueError):
            RudderController(paper_config(**bad))


def test_event_names_cues_and_values():
    ctl = RudderController(paper_config(**PAPER))
    d = feed(ctl, 3.0, tau=1.25, tau_sigma=0.5, entropy=2.0, yaw_rate=0.1)
    e = d.event.as_dict()
    assert e['cues'] == ['optic_flow', 'appearance']
    assert (e['t'], e['stamp'], e['tau'], e['tau_sigma'], e['entropy'], e['yaw_rate']) == (
        3.0, 3.0, 1.25, 0.5, 2.0, 0.1)


@pytest.mark.faults
def test_a_running_turn_keeps_the_sequence_it_started_with():
    ctl = RudderController(paper_config(**PAPER))
    assert feed(ctl, 0.0, entropy=1.0).event is not None          # -0.8 for 1.5 s
    ctl.config = paper_config(**PAPER, turn_commands=(0.6,), turn_durations=(0.2,))
    for t in (0.3, 1.0, 1.49):
        d = feed(ctl, t, entropy=1.0)
        assert (d.state, d.command) == ('turning', -0.8), t
    assert feed(ctl, 1.5, entropy=4.0).command == 0.0              # over after 1.5 s
    d = feed(ctl, 2.0, entropy=1.0)                                # the next turn: new one
    assert d.event is not None and d.command == 0.6
    assert feed(ctl, 2.2, entropy=4.0).command == 0.0


@pytest.mark.faults
def test_a_jump_back_in_time_ends_the_turn_and_says_so():
    ctl = RudderController(paper_config(**PAPER))
    assert feed(ctl, 100.0, entropy=1.0).event is not None
    assert feed(ctl, 100.3, entropy=1.0).command == -0.8
    # ros2 bag play --loop: time jumps back by 100 s in the middle of the turn
    d = ctl.step(0.5)
    assert d.command is None and d.state == 'stale'                # old cues are "future"
    assert 'time jumped back 99.8' in d.note and 'turn ended' in d.note
    assert ctl.sync.time_jumps == 1
    d = feed(ctl, 0.6)                                             # fresh cues: straight
    assert (d.state, d.command) == ('straight', 0.0)


@pytest.mark.faults
def test_turn_sequences_are_bounded():
    from delfly_avoid.base import params as P
    spec = P.spec('rudder_controller', 'paper.turn_sequence')
    assert P.validate(spec, [-0.8, 1e300]) is not None
    assert P.validate(spec, [-0.8, 10.0]) is None and P.validate(spec, [-0.8, 10.1])
    assert P.validate(spec, [-0.8, 0.1] * 16) is None
    assert 'at most 16' in P.validate(spec, [-0.8, 0.1] * 17)
    assert 'more than the 64' in P.validate(spec, [0.0] * 1000000)


def test_one_decision_per_image():
    ctl = RudderController(paper_config(**PAPER))
    feed(ctl, 0.0)
    ctl.update('flow', 0.1, (1.0, 0.5, math.radians(20.0)))      # fires, but the MAV yaws
    d = ctl.step(0.1)
    assert d.blocked_by_gate and d.stamp == 0.1
    for t in (0.11, 0.12, 0.13):          # no new image: no new decision, no new block
        d = ctl.step(t)
        assert (d.command, d.detections, d.blocked_by_gate) == (0.0, [], False)
    assert ctl.gate_blocks == 1
    ctl.update('flow', 0.05, (1.0, 0.5, 0.0))                    # older than one decided: late
    assert ctl.step(0.14).event is None and ctl.sync.late_images == 1
    ctl.update('flow', 0.15, (1.0, 0.5, 0.0))
    d = ctl.step(0.15)
    assert d.event is not None and d.event.stamp == 0.15 and d.stamp == 0.15


def test_the_entropy_of_a_later_image_is_not_used():
    ctl = RudderController(paper_config(**PAPER))
    ctl.update('appearance', 1.0, (4.0,))
    ctl.update('appearance', 1.2, (1.0,))          # a later image shows a wall ...
    ctl.update('flow', 1.1, (5.0, 0.5, 0.0))   # ... but this image's newest entropy is 4.0
    d = ctl.step(1.2)
    assert d.event is None and d.stamp == 1.1
    ctl.update('flow', 1.2, (5.0, 0.5, 0.0))
    d = ctl.step(1.2)
    assert d.event is not None and d.event.values['entropy'] == 1.0
    ctl2 = RudderController(paper_config(**PAPER))
    ctl2.update('appearance', 0.0, (1.0,))         # too old for the image of 0.6 s
    ctl2.update('appearance', 0.7, (4.0,))
    ctl2.update('flow', 0.6, (5.0, 0.5, 0.0))
    assert ctl2.step(0.7).event is None
    assert math.isnan(ctl2.entropy_for(0.6)) and ctl2.entropy_for(0.7) == 4.0


def test_reordered_and_dropped_cues_never_mix_images():
    """Deliver 2000 images' cues shuffled and thinned; every decision is one image's."""
    import random
    rng = random.Random(7)
    images = {}
    for k in range(2000):
        t = k / 30
        images[t] = {'tau': rng.choice([0.5, 1.5, 3.0]), 'tau_sigma': rng.choice([1.0, 3.0]),
                     'yaw_rate': math.radians(rng.choice([0.0, 20.0])),
                     'entropy': rng.choice([1.0, 3.0])}
    deliveries = []
    for t, v in images.items():
        if rng.random() < 0.8:
            deliveries.append((t + rng.uniform(0, 0.1), 'flow', t))
        if rng.random() < 0.5:
            deliveries.append((t + rng.uniform(0, 0.1), 'entropy', t))
    deliveries.sort()
    ctl = RudderController(paper_config(**PAPER, turn_durations=(0.2,)))
    seen_entropy, decisions = [], 0
    for now, kind, t in deliveries:
        v = images[t]
        if kind == 'flow':
            ctl.update('flow', t, (v['tau'], v['tau_sigma'], v['yaw_rate']))
        else:
            ctl.update('appearance', t, (v['entropy'],))
            seen_entropy.append(t)
        d = ctl.step(now)
        if not d.detections:
            continue
        decisions += 1
        img = images[d.stamp]
        # the optic-flow rule and the gate: that image's own values only
        own = detect(ctl.policy.rule, img['tau'], img['tau_sigma'], math.inf)
        used = [s for s in seen_entropy if s <= d.stamp and d.stamp - s <= 0.5]
        entropy = images[max(used)]['entropy'] if used else math.nan
        assert d.detections == detect(ctl.policy.rule, img['tau'], img['tau_sigma'], entropy)
        assert ('optic_flow' in d.detections) == bool(own)
        gate = abs(math.degrees(img['yaw_rate'])) >= 12.0
        assert d.blocked_by_gate == gate and (d.event is not None) == (not gate)
        if d.event is not None:
            assert d.event.values == {**img, 'entropy': entropy} or math.isnan(entropy)
    assert decisions > 300 and ctl.sync.late_images > 50 and ctl.turns > 100


def _flight_of_cues(n=1200, seed=3):
    """Cues of n images at 30 Hz with entropy on texton_entropy's 13 Hz gate (on stamps)."""
    from delfly_avoid.base.timing import RateGate
    rng = __import__('numpy').random.default_rng(seed)
    gate, images = RateGate(13.0), []
    for k in range(n):
        t = 1.0 + k / 30
        h = float(rng.uniform(2.1, 3.0)) if gate.due(t) else None
        images.append((t, float(rng.uniform(1.5, 30.0)), float(rng.uniform(0.1, 3.0)),
                       float(rng.normal(0, 0.1)), h))
    return images


def _events(images, rate, entropy_first):
    """Decide every image as a node would (a step on each arrival); return the events."""
    ctl = RudderController(paper_config(**PAPER, appearance_rate_hz=rate))
    events = []
    for t, tau, sigma, yaw, h in images:
        arrivals = [('flow', (tau, sigma, yaw))] + ([('appearance', (h,))]
                                                    if h is not None else [])
        for kind, values in (reversed(arrivals) if entropy_first else arrivals):
            ctl.update(kind, t, values)
            d = ctl.step(t)
            if d.event is not None:
                events.append((d.event.stamp, tuple(d.event.cues)))
    return events, ctl


def test_waiting_for_the_due_entropy_makes_decisions_independent_of_arrival_order():
    images = _flight_of_cues()
    first, ctl = _events(images, 13.0, entropy_first=True)
    later, ctl2 = _events(images, 13.0, entropy_first=False)
    assert first == later and len(first) > 10
    due = sum(h is not None for *_, h in images)
    # every due image waited but the first, when no entropy had come yet (inputs stale)
    assert ctl.sync.appearance_waits == 0 and ctl2.sync.appearance_waits == due - 1
    assert ctl2.sync.appearance_given_up == 0
    # without the wait the order changes what is decided: the test above can fail
    plain_first, _ = _events(images, 0.0, entropy_first=True)
    plain_later, _ = _events(images, 0.0, entropy_first=False)
    assert plain_first == first and plain_later != first


def test_an_entropy_that_never_comes_is_given_up_at_the_next_image():
    ctl = RudderController(paper_config(**PAPER, appearance_rate_hz=13.0))
    ctl.update('appearance', 0.9, (4.0,))
    ctl.update('flow', 1.0, (1.0, 0.5, 0.0))       # due, and its entropy is lost
    d = ctl.step(1.0)
    assert d.event is None and d.stamp is None and ctl.sync.appearance_waits == 1
    ctl.update('flow', 1.0 + 1 / 30, (1.0, 0.5, 0.0))   # not due: decided with the older entropy
    d = ctl.step(1.0 + 1 / 30)
    assert d.event.stamp == 1.0 + 1 / 30 and ctl.sync.appearance_given_up == 1
    assert d.event.values['entropy'] == 4.0


def test_the_gate_replica_keeps_texton_entropys_phase_when_the_first_flows_are_lost():
    """Lock-step start: the controller may miss an image's optic flow, never its entropy."""
    images = _flight_of_cues(n=300, seed=5)
    for lost in (1, 2, 5):
        ctl = RudderController(paper_config(**PAPER, use_optic_flow=False,
                                            appearance_rate_hz=13.0))
        for k, (t, tau, sigma, yaw, h) in enumerate(images):
            if k >= lost:
                ctl.update('flow', t, (tau, sigma, yaw))
                ctl.step(t)
            if h is not None:
                ctl.update('appearance', t, (h,))
                ctl.step(t)
        due_after = sum(h is not None for *_, h in images[lost:])
        # every later image with an entropy coming waited for it; none waited in vain
        assert ctl.sync.appearance_given_up == 0, lost
        assert ctl.sync.appearance_waits == due_after, lost
