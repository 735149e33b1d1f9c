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

"""The ablation flies the shipped controller, each ingredient changed once, and fig. 6."""

from delfly_avoid.base import params as P
from delfly_avoid.tools.ablation import variants


def test_each_variant_changes_one_ingredient_against_the_shipped_controller():
    d = P.defaults('rudder_controller')
    rows = variants()
    labels = [label for label, _ in rows]
    assert labels[0] == 'adaptive, as shipped' and rows[0][1] == {'controller': 'adaptive'}
    from delfly_avoid.control import registry
    others = [name for name in registry.POLICIES if name != 'adaptive']
    assert others[0] == 'paper' and rows[-len(others):] == [
        (f'{name}, as shipped', {'controller': name}) for name in others]
    assert len(set(labels)) == len(labels)
    rows = rows[:-len(others)] + [None]          # the adaptive ones, then a stand-in
    for label, control in rows[1:-1]:
        assert control['controller'] == 'adaptive'
        changed = {k: v for k, v in control.items() if k != 'controller'}
        # every variant flies something other than the shipped value of what it changes
        assert changed and all(d[k] != v for k, v in changed.items()), label
    by_key = {k: v for _, c in rows[1:-1] for k, v in c.items() if k != 'controller'}
    assert by_key['adaptive.side_rule'] != d['adaptive.side_rule']
    assert (by_key['adaptive.chain_window_s'] > 0) == (d['adaptive.chain_window_s'] == 0)
    assert (by_key['adaptive.half_appearance.entropy_threshold'] > 0) == \
        (d['adaptive.half_appearance.entropy_threshold'] == 0)
    assert by_key['adaptive.turn_max_s'] == d['adaptive.turn_min_s']
