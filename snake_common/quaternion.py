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
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(m, dtype=float).tolist()
    # Shepperd's method: divide by the largest of the four candidate terms (no cancellation).
    trace = r00 + r11 + r22
    big = max(trace, r00, r11, r22)
    if big == trace:
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        q = ((r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, s / 4)
    elif big == r00:
        s = 2.0 * math.sqrt(max(1.0 + r00 - r11 - r22, 0.0))
        q = (s / 4, (r01 + r10) / s, (r02 + r20) / s, (r21 - r12) / s)
    elif big == r11:
        s = 2.0 * math.sqrt(max(1.0 - r00 + r11 - r22, 0.0))
        q = ((r01 + r10) / s, s / 4, (r12 + r21) / s, (r02 - r20) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 - r00 - r11 + r22, 0.0))
        q = ((r02 + r20) / s, (r12 + r21) / s, s / 4, (r10 - r01) / s)
    sign = -1.0 if q[3] < 0.0 else 1.0
    return unit(*(sign * c for c in q))


def multiply(a: typing.Sequence[float],
             b: typing.Sequence[float]) -> tuple[float, float, float, float]:
    """Return the Hamilton product a * b of quaternions (x, y, z, w): b first, then a."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def from_axis_angle(axis: typing.Sequence[float],
                    angle: float) -> tuple[float, float, float, float]:
    """Return the quaternion (x, y, z, w) of a rotation by angle (rad) about a unit axis."""
    s = math.sin(angle / 2.0)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2.0))
