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

"""
Unit quaternions (x, y, z, w), as ROS messages and PyBullet give them: the one set of helpers.

yaw() for one quaternion, yaws() for an array of them, matrix() for one rotation matrix (a
plain numpy expression: about 3 us, 8x faster than scipy's Rotation for a single quaternion;
for thousands at once, scipy.spatial.transform.Rotation.from_quat(q).as_matrix() is faster).
"""

import math
import typing

import numpy as np
import numpy.typing as npt


def unit(x: float, y: float, z: float, w: float) -> tuple[float, float, float, float]:
    """
    Return the quaternion scaled to unit norm, a tuple (x, y, z, w).

    Scaled by its largest component first, so that finite but huge components do not
    overflow. Raises ValueError, naming the quaternion, for a non-finite or near-zero one.
    """
    comps = (x, y, z, w)
    if not all(math.isfinite(c) for c in comps):
        raise ValueError(f'orientation {comps} is not finite')
    scale = max(abs(c) for c in comps)
    if scale < 1e-150:
        raise ValueError(f'orientation {comps} has a (near) zero norm')
    scaled = [c / scale for c in comps]
    norm = math.sqrt(sum(c * c for c in scaled))
    if norm < 1e-6:
        raise ValueError(f'orientation {comps} has a (near) zero norm')
    ux, uy, uz, uw = (c / norm for c in scaled)
    return ux, uy, uz, uw


def yaw(x: float, y: float, z: float, w: float) -> float:
    """Return the yaw angle (rad, about z, in (-pi, pi]) of a unit quaternion; 0 for zero."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaws(quats: npt.ArrayLike) -> np.ndarray:
    """Return the yaw (rad, in (-pi, pi]) of each quaternion of an array shaped (..., 4), xyzw."""
    q = np.asarray(quats, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def matrix(q: typing.Sequence[float] | np.ndarray) -> np.ndarray:
    """Return the 3x3 rotation matrix of the unit quaternion q (x, y, z, w)."""
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def from_matrix(m: npt.ArrayLike) -> tuple[float, float, float, float]:
    """Return the unit quaternion (x, y, z, w), w >= 0, of the 3x3 rotation matrix m."""
    r = np.asarray(m, dtype=float)
    # Shepperd's method: divide by the largest of the four candidate terms (no cancellation).
    t = (r[0, 0] + r[1, 1] + r[2, 2], r[0, 0], r[1, 1], r[2, 2])
    k = int(np.argmax(t))
    if k == 0:
        s = 2.0 * math.sqrt(max(1.0 + t[0], 0.0))
        q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4)
    elif k == 1:
        s = 2.0 * math.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 0.0))
        q = (s / 4, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s)
    elif k == 2:
        s = 2.0 * math.sqrt(max(1.0 - r[0, 0] + r[1, 1] - r[2, 2], 0.0))
        q = ((r[0, 1] + r[1, 0]) / s, s / 4, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 - r[0, 0] - r[1, 1] + r[2, 2], 0.0))
        q = ((r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, s / 4, (r[1, 0] - r[0, 1]) / s)
    sign = -1.0 if q[3] < 0.0 else 1.0
    return unit(*(sign * float(c) for c in q))
