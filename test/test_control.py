# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""The fig. 6 state machine with a fake clock."""

import math

from delfly_avoid.control import ControlConfig, detect, RudderController
from delfly_avoid.params import PAPER_THRESHOLDS
import pytest

NAN = math.nan
SAFE = {'tau': 5.0, 'tau_sigma': 0.5, 'yaw_rate': 0.0, 'entropy': 4.0}
# the rule with the paper's literal thresholds (the shipped entropy default is calibrated)
PAPER = dict(PAPER_THRESHOLDS)


def feed(ctl, t, **values):
    v = dict(SAFE, **values)
    for k, x in v.items():
        ctl.update_cue(k, x, t)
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
    assert detect(ControlConfig(**PAPER), tau, sigma, entropy) == fired


def test_full_turn_runs_to_the_end_without_retrigger():
    ctl = RudderController(ControlConfig(**PAPER))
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
    ctl = RudderController(ControlConfig(**PAPER, input_timeout=10.0))
    feed(ctl, 10.0, tau=1.0, tau_sigma=0.5)
    assert ctl.step(11.499).command == -0.8
    d = ctl.step(11.5)           # the cue still fires after the turn: a new turn at once
    assert d.event is not None and d.command == -0.8 and ctl.turns == 2
    ctl.update_cue('tau', 5.0, 13.0)
    assert ctl.step(13.0).command == 0.0 and ctl.state == 'straight'


def test_yaw_gate_blocks_and_then_allows():
    ctl = RudderController(ControlConfig(**PAPER))
    d = feed(ctl, 0.0, entropy=1.0, yaw_rate=math.radians(15.0))
    assert d.command == 0.0 and d.blocked_by_gate and d.event is None
    d = feed(ctl, 0.1, entropy=1.0, yaw_rate=math.radians(-12.0))     # |yaw| >= gate
    assert d.blocked_by_gate
    d = feed(ctl, 0.2, entropy=1.0, yaw_rate=math.radians(-11.9))
    assert d.event is not None and d.command == -0.8
    assert ctl.gate_blocks == 2


def test_unknown_yaw_does_not_block():
    ctl = RudderController(ControlConfig(**PAPER))
    assert feed(ctl, 0.0, entropy=1.0, yaw_rate=NAN).event is not None


@pytest.mark.parametrize('use_of, use_app, values, turns', [
    (True, False, {'entropy': 1.0}, False),
    (True, False, {'tau': 1.0}, True),
    (False, True, {'tau': 1.0}, False),
    (False, True, {'entropy': 1.0}, True),
])
def test_single_cue_modes(use_of, use_app, values, turns):
    ctl = RudderController(ControlConfig(**PAPER, use_optic_flow=use_of,
                                         use_appearance=use_app))
    assert (feed(ctl, 0.0, **values).event is not None) == turns


def test_appearance_only_needs_no_optic_flow_topics():
    ctl = RudderController(ControlConfig(**PAPER, use_optic_flow=False))
    ctl.update_cue('entropy', 1.0, 0.0)
    d = ctl.step(0.0)
    assert d.command == -0.8 and d.event.values['tau'] is not None


def test_nan_cues_never_trigger():
    ctl = RudderController(ControlConfig(**PAPER))
    for k in range(100):
        d = feed(ctl, k / 30, tau=NAN, tau_sigma=NAN, entropy=NAN, yaw_rate=NAN)
        assert d.command == 0.0 and d.event is None


def test_stale_inputs_stop_commands_and_abort_the_turn():
    ctl = RudderController(ControlConfig(**PAPER))
    assert ctl.step(0.0).command is None                 # nothing received yet
    feed(ctl, 0.0, entropy=1.0)                          # turn starts at 0
    assert ctl.step(0.5).command == -0.8                 # 0.5 s: still fresh
    d = ctl.step(0.51)
    assert d.command is None and d.state == 'stale' and set(d.stale) == {
        'tau', 'tau_sigma', 'entropy'}
    ctl.update_cue('entropy', 4.0, 0.6)                  # one cue back is not enough
    assert ctl.step(0.6).command is None
    d = feed(ctl, 0.7)
    assert d.command == 0.0 and d.state == 'straight'    # the aborted turn is not resumed
    ctl2 = RudderController(ControlConfig(**PAPER, use_optic_flow=False))
    ctl2.update_cue('entropy', 4.0, 0.0)
    ctl2.update_cue('tau', 1.0, -10.0)                   # stale but not required
    assert ctl2.step(0.1).command == 0.0


def test_sequence_parameter_and_validation():
    cfg = ControlConfig(turn_commands=(-1.0, 0.5, 0.0), turn_durations=(0.5, 0.25, 0.25),
                        input_timeout=10.0)
    ctl = RudderController(cfg)
    feed(ctl, 0.0, tau=1.0, tau_sigma=0.1)
    ctl.update_cue('tau', 5.0, 0.05)
    assert [ctl.step(t).command for t in (0.1, 0.6, 0.8, 1.01)] == [-1.0, 0.5, 0.0, 0.0]
    assert ctl.state == 'straight'
    for bad in ({'turn_commands': (-0.8,), 'turn_durations': (1.0, 1.0)},
                {'turn_commands': (-1.5,)}, {'turn_durations': (0.0,)},
                {'use_optic_flow': False, 'use_appearance': False}):
        with pytest.raises(ValueError):
            RudderController(ControlConfig(**bad))


def test_event_names_cues_and_values():
    ctl = RudderController(ControlConfig(**PAPER))
    d = feed(ctl, 3.0, tau=1.25, tau_sigma=0.5, entropy=2.0, yaw_rate=0.1)
    e = d.event.as_dict()
    assert e['cues'] == ['optic_flow', 'appearance']
    assert (e['t'], e['tau'], e['tau_sigma'], e['entropy'], e['yaw_rate']) == (
        3.0, 1.25, 0.5, 2.0, 0.1)


def test_a_running_turn_keeps_the_sequence_it_started_with():
    ctl = RudderController(ControlConfig(**PAPER))
    assert feed(ctl, 0.0, entropy=1.0).event is not None          # -0.8 for 1.5 s
    ctl.config = ControlConfig(**PAPER, turn_commands=(0.6,), turn_durations=(0.2,))
    for t in (0.3, 1.0, 1.49):
        d = feed(ctl, t, entropy=1.0)
        assert (d.state, d.command) == ('turning', -0.8), t
    assert feed(ctl, 1.5, entropy=4.0).command == 0.0              # over after 1.5 s
    d = feed(ctl, 2.0, entropy=1.0)                                # the next turn: new one
    assert d.event is not None and d.command == 0.6
    assert feed(ctl, 2.2, entropy=4.0).command == 0.0


def test_a_jump_back_in_time_ends_the_turn_and_says_so():
    ctl = RudderController(ControlConfig(**PAPER))
    assert feed(ctl, 100.0, entropy=1.0).event is not None
    assert feed(ctl, 100.3, entropy=1.0).command == -0.8
    # ros2 bag play --loop: time jumps back by 100 s in the middle of the turn
    d = ctl.step(0.5)
    assert d.command is None and d.state == 'stale'                # old cues are "future"
    assert 'time jumped back 99.8' in d.note and 'turn ended' in d.note
    assert ctl.time_jumps == 1
    d = feed(ctl, 0.6)                                             # fresh cues: straight
    assert (d.state, d.command) == ('straight', 0.0)


def test_turn_sequences_are_bounded():
    from delfly_avoid import params as P
    spec = P.spec('rudder_controller', 'turn_sequence')
    assert P.validate(spec, [-0.8, 1e300]) is not None
    assert P.validate(spec, [-0.8, 10.0]) is None and P.validate(spec, [-0.8, 10.1])
    assert P.validate(spec, [-0.8, 0.1] * 16) is None
    assert 'at most 16' in P.validate(spec, [-0.8, 0.1] * 17)
    assert 'more than the 64' in P.validate(spec, [0.0] * 1000000)
