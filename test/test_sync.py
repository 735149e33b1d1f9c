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
The synchroniser alone: which image is decided, when, and with which of its cues.

``ImageSync`` knows no policy; these are its known answers with no policy behind it: one
decision per stamp, the entropy of an image within ``input_timeout`` before it, late
images, staleness by stamps, a jump back in time, the lock-step wait for an image's own
entropy, and the wait for the half cues a policy names (``needs``).
"""

import math

from delfly_avoid.base.timing import RateGate
from delfly_avoid.control import ControlConfig, HALF_CUES, ImageSync


def sync(**shared):
    return ImageSync(ControlConfig(**shared))


def test_each_stamp_is_decided_once_with_its_own_cues():
    s = sync()
    s.update('appearance', 1.0, (2.0,))
    s.update('flow', 1.0, (1.0, 0.5, 0.0))
    s.update('flow_halves', 1.0, (2.0, 3.0))
    img = s.next_image(1.0)
    assert (img.stamp, img.tau, img.entropy, img.tau_left, img.tau_right) == (
        1.0, 1.0, 2.0, 2.0, 3.0)
    assert s.next_image(1.1) is None                      # decided once
    s.update('flow', 0.9, (1.0, 0.5, 0.0))                     # older than one decided
    assert s.next_image(1.1) is None and s.late_images == 1


def test_the_entropy_of_an_image_is_the_newest_within_input_timeout_before_it():
    s = sync(input_timeout=0.5)
    s.update('appearance', 1.0, (2.0,))
    s.update('appearance', 1.3, (3.0,))
    s.update('appearance', 1.8, (9.0,))                            # after the image: not its
    assert s.entropy_for(1.5) == 3.0 and s.entropy_for(1.2) == 2.0
    assert math.isnan(s.entropy_for(0.9)) and math.isnan(s.entropy_for(2.4))
    s.update('flow', 1.5, (1.0, 0.5, 0.0))
    assert s.next_image(1.5).entropy == 3.0


def test_staleness_is_judged_on_stamps_per_cue_in_use():
    s = sync(input_timeout=0.5)
    assert s.stale_cues(0.0) == ['optic_flow', 'appearance']
    s.update('flow', 1.0, (1.0, 0.5, 0.0))
    s.update('appearance', 1.0, (2.0,))
    assert s.stale_cues(1.5) == [] and s.stale_cues(1.51) == ['optic_flow', 'appearance']
    assert sync(use_appearance=False).stale_cues(0.0) == ['optic_flow']


def test_a_jump_back_forgets_the_future():
    s = sync()
    s.update('flow', 5.0, (1.0, 0.5, 0.0))
    s.update('appearance', 5.0, (2.0,))
    assert s.jumped_back(5.0) == 0.0 and s.next_image(5.0).stamp == 5.0
    assert s.jumped_back(1.0) == 4.0 and s.time_jumps == 1
    assert s.flow is None and s.entropies == [] and s.decided is None
    s.update('flow', 1.1, (1.0, 0.5, 0.0))
    assert s.next_image(1.1).stamp == 1.1                 # decided again after the jump


def test_lockstep_an_image_waits_for_its_own_entropy_when_one_is_due():
    s = sync(appearance_rate_hz=13.0)
    gate, due = RateGate(13.0), []
    for k in range(30):
        t = round(1.0 + k / 30, 6)
        if gate.due(t):
            due.append(t)
    s.update('appearance', due[0], (2.0,))                         # the gate replica starts here
    s.update('flow', due[0], (1.0, 0.5, 0.0))
    assert s.next_image(due[0]).entropy == 2.0
    t = due[1]
    s.update('flow', t, (1.0, 0.5, 0.0))
    assert s.next_image(t) is None and s.appearance_waits == 1      # its entropy is due
    s.update('appearance', t, (3.0,))
    assert s.next_image(t).entropy == 3.0
    after = round(t + 1 / 30, 6)                          # not due: decided at once
    s.update('flow', after, (1.0, 0.5, 0.0))
    assert s.next_image(after).entropy == 3.0 and s.appearance_waits == 1


def test_the_half_cues_are_waited_for_only_when_named_and_once_seen():
    s = sync()
    s.update('flow_halves', 0.5, (2.0, 3.0))                         # halves have come once
    s.update('flow', 1.0, (1.0, 0.5, 0.0))
    s.update('appearance', 1.0, (2.0,))
    assert s.next_image(1.0) is not None                  # nothing named: no wait
    s.needs = frozenset({'flow_halves'})
    s.update('flow', 1.1, (1.0, 0.5, 0.0))
    assert s.next_image(1.1) is None and s.halves_waits == 1
    s.update('flow_halves', 1.1, (4.0, 5.0))
    img = s.next_image(1.1)
    assert (img.tau_left, img.tau_right) == (4.0, 5.0)
    assert math.isnan(img.entropy_left)                   # entropy halves never came
    assert set(HALF_CUES) == {'flow_halves', 'appearance_halves'}


def test_lockstep_the_first_image_waits_for_its_halves_whichever_message_comes_first():
    # the same image decided with the same halves, the flow message first or the sides'
    for flow_first in (True, False):
        s = sync(appearance_rate_hz=13.0)
        s.needs = frozenset({'flow_halves'})
        if not flow_first:
            s.update('flow_halves', 1.0, (2.0, 3.0))
        s.update('flow', 1.0, (1.0, 0.5, 0.0))
        if flow_first:
            assert s.next_image(1.0) is None and s.halves_waits == 1
            s.update('flow_halves', 1.0, (2.0, 3.0))
        img = s.next_image(1.0)
        assert (img.stamp, img.tau_left, img.tau_right) == (1.0, 2.0, 3.0)


def test_lockstep_halves_that_never_come_are_given_up_after_a_few_images():
    s = sync(appearance_rate_hz=13.0)
    s.needs = frozenset({'flow_halves'})
    decided = []
    for k in range(6):
        t = round(1.0 + k / 30, 6)
        s.update('flow', t, (1.0, 0.5, 0.0))
        img = s.next_image(t)
        decided.append(img is not None)
    g = ImageSync.HALVES_GIVE_UP
    assert decided == [False] * g + [True] * (6 - g)       # a node that sends none
    assert s.appearance_given_up == g
    real_time = sync()                                      # real time: never awaited
    real_time.needs = frozenset({'flow_halves'})
    real_time.update('flow', 1.0, (1.0, 0.5, 0.0))
    assert math.isnan(real_time.next_image(1.0).tau_left)


def test_the_counters_are_by_name():
    s = sync()
    s.update('flow', 1.0, (1.0, 0.5, 0.0))
    s.next_image(1.0)
    s.update('flow', 0.5, (1.0, 0.5, 0.0))
    assert s.counters() == {'time_jumps': 0, 'late_images': 1, 'appearance_waits': 0,
                            'appearance_given_up': 0, 'halves_waits': 0}
