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
Closed-loop tuning of the controller: an objective over flights and a search space.

The pieces, in the way of Optuna's examples (a plain objective, the study outside it):

* :func:`score` turns the summaries of one trial's flights into one number to minimise:
  collisions first, then time spent turning, then the room left unvisited;
* :func:`space` is the searched parameters of a policy, each with its range, from the
  policy registry: only general ones, no room-specific constant;
* :func:`suggest` draws a trial's parameters from an Optuna trial.

The flights themselves are flight jobs (``delfly_avoid/runs``: one function flies them on
a process pool or a ``distributed.Client``).

Optuna is an optional extra (``pip install .[tune]``); nothing here imports it at module
level, and the flight nodes never import this module. No rclpy.
"""

import math

from ..sim.metrics import per_room, rates

# the weights of the objective: a controller that turns all the time (turning fraction 1,
# coverage ~0.1) scores about 2 x 1 + 2 x 0.9 = 3.8, worse than the paper's controller
# in the office (1.1 collisions a minute, turning 0.27, coverage 0.46: 2.7)
TURNING_WEIGHT = 2.0
COVERAGE_WEIGHT = 2.0
# against a reference controller flown on the same flights (fig. 6's, by default), a room
# may turn at most TURNING_SLACK more and must cover at least COVERAGE_SHARE of its floor;
# each 0.01 missed costs 0.01 x FLOOR_WEIGHT, a tenth of a collision a minute
TURNING_SLACK, COVERAGE_SHARE, FLOOR_WEIGHT = 0.05, 0.9, 10.0


def reference_floors(summaries):
    """Return {room: (turning fraction, coverage)} of the reference controller's flights."""
    rooms = per_room(summaries)
    return {r: (rooms[r]['turning_fraction'], rooms[r]['coverage']) for r in sorted(rooms)}


def floor_misses(summaries, floors):
    """
    Return the sum over rooms of the turning above and the coverage below the floors.

    Only the rooms flown count (a trial that flies a sample of the rooms is held to the
    floors of its sample).
    """
    missed = 0.0
    flown = {s['room'] for s in summaries}
    for room, (turning_ref, coverage_ref) in floors.items():
        if room not in flown:
            continue
        r = rates([s for s in summaries if s['room'] == room])
        missed += max(0.0, r['turning_fraction'] - turning_ref - TURNING_SLACK)
        missed += max(0.0, COVERAGE_SHARE * coverage_ref - r['coverage'])
    return missed


def score(summaries, turning_weight=TURNING_WEIGHT, coverage_weight=COVERAGE_WEIGHT,
          floors=None):
    """
    Return the objective of a set of flights (lower is better).

    collisions per minute (over all flights) + turning_weight x the mean turning fraction
    + coverage_weight x (1 - the mean coverage). A collision costs more than any
    difference of turning or coverage between sensible controllers; among equally safe
    ones, the one that turns less and sees more of the room wins, and one that circles
    loses even without a collision. With ``floors`` ({room: (turning, coverage)} of a
    reference controller on the same flights, :func:`reference_floors`), every room that
    turns more than its reference plus TURNING_SLACK, or covers less than COVERAGE_SHARE
    of it, adds FLOOR_WEIGHT x the amount missed.
    """
    if not summaries:
        return math.inf
    r = rates(summaries)
    value = (r['collisions_per_min'] + turning_weight * r['turning_fraction'] +
             coverage_weight * (1.0 - r['coverage']))
    if floors:
        value += FLOOR_WEIGHT * floor_misses(summaries, floors)
    return value


def space(controller=None):
    """
    Return {rudder_controller parameter: Range} searched for a policy (default: DEFAULT).

    The policy's own space (its Plugin's), under its prefix: only general parameters, no
    room-specific constant.
    """
    from ..control import registry
    name = controller or registry.DEFAULT
    return {f'{name}.{k}': r for k, r in registry.plugin(name).search_space().items()}


def _policy_of(space_):
    names = {k.split('.', 1)[0] for k in space_}
    if len(names) != 1:
        raise ValueError(f'a search space covers one policy, not {sorted(names)}')
    return names.pop()


def suggest(trial, space_=None):
    """Return the rudder_controller parameters of an Optuna trial (``controller`` too)."""
    space_ = space_ or space()
    params = {}
    for name, r in space_.items():
        if r.choices:
            params[name] = trial.suggest_categorical(name, list(r.choices))
        else:
            params[name] = trial.suggest_float(name, r.lo, r.hi)
    return controller_params(params)


def start_values(space_=None):
    """
    Return the package's default parameters as searched values: the study's first trial.

    A study that starts from the shipped controller can only improve on it (on the
    training flights); values outside a range are moved to its edge.
    """
    from ..control import registry
    space_ = space_ or space()
    policy = _policy_of(space_)
    plugin = registry.plugin(policy)
    cfg = plugin.make_config()
    out = {}
    for name, r in space_.items():
        key = name[len(policy) + 1:]
        value = plugin.searched(cfg, key) if plugin.searched else getattr(cfg, key)
        out[name] = value if r.choices else min(max(float(value), r.lo), r.hi)
    return out


def controller_params(searched):
    """Return rudder_controller parameters from searched values (``controller`` included)."""
    from ..control import registry
    if not searched:
        return {}
    policy = _policy_of({k: v for k, v in searched.items() if k != 'controller'})
    plugin = registry.plugin(policy)
    own = {k[len(policy) + 1:]: v for k, v in searched.items() if k != 'controller'}
    own = plugin.resolve(own) if plugin.resolve else own
    return {'controller': policy, **{f'{policy}.{k}': v for k, v in own.items()}}
