# Copyright 2026 snake_robot contributors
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

"""The one quaternion helper: hand values, huge components, bad quaternions."""

import math

import pytest

from snake_common import quaternion


def test_yaw_of_a_turn_about_z():
    half = 0.3 / 2.0
    assert quaternion.yaw(0.0, 0.0, math.sin(half), math.cos(half)) == pytest.approx(0.3)
    assert quaternion.yaw(0.0, 0.0, 1.0, 0.0) == pytest.approx(math.pi)


def test_finite_huge_components_are_scaled_not_overflowed():
    q = quaternion.unit(0.0, 0.0, 1e300, 1e300)
    assert math.hypot(*q) == pytest.approx(1.0)
    assert quaternion.yaw(*q) == pytest.approx(math.pi / 2.0)


@pytest.mark.parametrize('q, text', [((0.0, 0.0, 0.0, 0.0), 'zero norm'),
                                     ((0.0, 0.0, math.nan, 1.0), 'not finite'),
                                     ((0.0, math.inf, 0.0, 1.0), 'not finite')])
def test_bad_quaternions_are_refused_by_name(q, text):
    with pytest.raises(ValueError, match=text):
        quaternion.unit(*q)
