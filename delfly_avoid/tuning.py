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
Closed-loop tuning of the controller: an objective over flights, flown on a Dask client.

The pieces, in the way of Optuna's examples (a plain objective, the study outside it):

* :func:`fly_summary` flies one in-process lock-step flight (``sim/lockstep.py``) and
  returns its summary: the unit of work that a Dask worker runs;
* :func:`score` turns the summaries of one trial's flights into one number to minimise:
  collisions first, then time spent turning, then the room left unvisited;
* :func:`space` is the searched parameters of a policy, each with its range, from the
  policy registry: only general ones, no room-specific constant;
* :func:`suggest` draws a trial's parameters from an Optuna trial;
* :func:`fly_all` maps flights over a ``distributed.Client`` and yields the summaries as
  they finish.

Optuna and Dask are an optional extra (``pip install .[tune]``); nothing here imports
them at module level, and the flight nodes never import this module. No rclpy.
"""

from dataclasses import dataclass
import math

# the weights of the objective: a controller that turns all the time (turning fraction 1,
# coverage ~0.1) scores about 2 x 1 + 2 x 0.9 = 3.8, worse than the paper's controller
# in the office (1.1 collisions a minute, turning 0.27, coverage 0.46: 2.7)
TURNING_WEIGHT = 2.0
COVERAGE_WEIGHT = 2.0
# against a reference controller flown on the same flights (fig. 6's, by default), a room
# may turn at most TURNING_SLACK more and must cover at least COVERAGE_SHARE of its floor;
# each 0.01 missed costs 0.01 x FLOOR_WEIGHT, a tenth of a collision a minute
TURNING_SLACK, COVERAGE_SHARE, FLOOR_WEIGHT = 0.05, 0.9, 10.0


def totals(summaries):
    """Return collisions a minute, the mean turning fraction and the mean coverage."""
    minutes = sum(s['flight_time_s'] for s in summaries) / 60.0
    n = max(len(summaries), 1)
    return (sum(s['collisions'] for s in summaries) / max(minutes, 1e-9),
            sum(s['turning_fraction'] for s in summaries) / n,
            sum(s['coverage'] for s in summaries) / n)


def reference_floors(summaries):
    """Return {room: (turning fraction, coverage)} of the reference controller's flights."""
    rooms = sorted({s['room'] for s in summaries})
    return {r: totals([s for s in summaries if s['room'] == r])[1:] for r in rooms}


def floor_misses(summaries, floors):
    """Return the sum over rooms of the turning above and the coverage below the floors."""
    missed = 0.0
    for room, (turning_ref, coverage_ref) in floors.items():
        _, turning, coverage = totals([s for s in summaries if s['room'] == room])
        missed += max(0.0, turning - turning_ref - TURNING_SLACK)
        missed += max(0.0, COVERAGE_SHARE * coverage_ref - coverage)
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
    collisions, turning, coverage = totals(summaries)
    value = collisions + turning_weight * turning + coverage_weight * (1.0 - coverage)
    if floors:
        value += FLOOR_WEIGHT * floor_misses(summaries, floors)
    return value


def space(controller=None):
    """
    Return {rudder_controller parameter: Range} searched for a policy (default: DEFAULT).

    The policy's own space (its Plugin's), under its prefix: only general parameters, no
    room-specific constant.
    """
    from .control import registry
    name = controller or registry.DEFAULT
    return {f'{name}.{k}': r for k, r in registry.plugin(name).space.items()}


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
    from .control import registry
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
    from .control import registry
    if not searched:
        return {}
    policy = _policy_of({k: v for k, v in searched.items() if k != 'controller'})
    plugin = registry.plugin(policy)
    own = {k[len(policy) + 1:]: v for k, v in searched.items() if k != 'controller'}
    own = plugin.resolve(own) if plugin.resolve else own
    return {'controller': policy, **{f'{policy}.{k}': v for k, v in own.items()}}


@dataclass(frozen=True)
class Flight:
    """One flight of a study: where, which seed, how long, with which controller."""

    room: str
    seed: int
    duration: float
    control: dict
    degradation: float = 0.5


def fly_summary(flight):
    """Fly one in-process lock-step flight; return its summary (the work of a worker)."""
    from .sim.lockstep import fly, FlightConfig
    f = fly(FlightConfig(room=flight.room, seed=flight.seed, duration=flight.duration,
                         degradation=flight.degradation, control=dict(flight.control),
                         rule='paper'))
    s = f.summary()
    s['seed'] = flight.seed
    return s


def fly_all(client, flights):
    """Map ``flights`` over a distributed.Client; yield (index, summary) as each finishes."""
    from distributed import as_completed
    futures = client.map(fly_summary, list(flights), pure=False)
    index = {f.key: k for k, f in enumerate(futures)}
    for future in as_completed(futures):
        yield index[future.key], future.result()
