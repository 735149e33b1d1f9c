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

"""Room geometry: a box's walls and the distance of points to walls, on known answers."""

import math

from delfly_avoid.sim.geometry import box_corners, box_walls, distance_to_segments
from delfly_avoid.sim.world import Room
import numpy as np
import pytest

SQUARE = [[0, 0, 2, 0], [2, 0, 2, 2], [2, 2, 0, 2], [0, 2, 0, 0]]


def test_distances_to_a_square_are_the_nearest_side_or_corner():
    x = np.array([1.0, 0.5, 3.0, -1.0, 1.0])
    y = np.array([1.0, 1.8, 3.0, 1.0, -0.5])
    want = [1.0, 0.2, math.sqrt(2.0), 1.0, 0.5]
    assert distance_to_segments(SQUARE, x, y) == pytest.approx(want, abs=1e-12)
    assert distance_to_segments(SQUARE, 1.0, 0.25).ndim == 0
    assert float(distance_to_segments(SQUARE, 1.0, 0.25)) == pytest.approx(0.25)
    # a grid of points keeps its shape
    gx, gy = np.meshgrid([0.5, 1.0, 1.5], [0.5, 1.0], indexing='ij')
    d = distance_to_segments(SQUARE, gx, gy)
    assert d.shape == (3, 2) and d[1, 1] == pytest.approx(1.0)


def test_a_turned_box_has_its_corners_turned():
    corners = [(0.0, 1.5), (2.0, 1.5), (2.0, 2.5), (0.0, 2.5)]
    assert box_corners((1.0, 2.0), (2.0, 1.0)) == corners
    turned = np.array(box_corners((0.0, 0.0), (2.0, 1.0), 90.0))
    assert turned == pytest.approx(np.array([[0.5, -1.0], [0.5, 1.0], [-0.5, 1.0],
                                             [-0.5, -1.0]]), abs=1e-12)
    walls = box_walls((0.0, 0.0), (2.0, 2.0))
    assert [w[2:] for w in walls] == [w[:2] for w in walls[1:] + walls[:1]]   # closed


def test_a_rooms_clearance_of_many_points_is_that_of_each():
    room = Room({'walls': [{'from': w[:2], 'to': w[2:]} for w in
                           [[0, 0, 4, 0], [4, 0, 4, 3], [4, 3, 0, 3], [0, 3, 0, 0]]],
                 'boxes': [{'center': [3.0, 1.5], 'size': [0.5, 0.5], 'yaw_deg': 45.0}]})
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0.1, 3.9, 50), rng.uniform(0.1, 2.9, 50)
    many = room.clearance(x, y)
    assert isinstance(room.clearance(1.0, 1.0), float)
    assert np.array_equal(many, [room.clearance(a, b) for a, b in zip(x, y)])
    assert room.clearance(1.0, 1.5) == pytest.approx(1.0)       # the left wall
    # the turned box's corner points at -x: 3 - 0.25 * sqrt(2) from the origin along x
    assert room.clearance(2.0, 1.5) == pytest.approx(1.0 - 0.25 * math.sqrt(2.0))
