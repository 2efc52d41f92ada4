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

import numpy as np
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


def test_from_matrix_multiply_and_axis_angle_agree_with_scipy():
    from scipy.spatial.transform import Rotation
    rng = np.random.default_rng(7)
    for q in Rotation.random(50, random_state=3).as_quat():
        r = Rotation.from_quat(q).as_matrix()
        got = quaternion.from_matrix(r)
        assert got[3] >= 0.0
        assert np.allclose(Rotation.from_quat(got).as_matrix(), r, atol=1e-12)
    for _ in range(20):
        a, b = Rotation.random(2, random_state=int(rng.integers(1000))).as_quat()
        ab = quaternion.multiply(a, b)
        assert np.allclose(Rotation.from_quat(ab).as_matrix(),
                           Rotation.from_quat(a).as_matrix() @ Rotation.from_quat(b).as_matrix())
    axis = np.array([0.0, -1.0, 0.0])
    q = quaternion.from_axis_angle(axis, 0.7)
    assert np.allclose(Rotation.from_quat(q).as_rotvec(), 0.7 * axis)
