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
The URDF's kinematics and the snake's virtual chassis (pure: numpy, no rclpy, no pybullet).

    chain = Chain(build_urdf(9))
    chain.fixed                       # (parent, child, xyz, quat): robot_state_publisher's
                                      #   /tf_static
    chain.moving_transforms(q)        # the same for the revolute joints at angles q (by name)
    xyz, quat = chain.virtual_chassis(q)   # base_link -> virtual_chassis

The virtual chassis (Rollinson and Choset, "Virtual chassis for snake robots", IROS 2011)
is the body's own frame: its origin at the mean of the segments' centres (their centre of
mass: the segments weigh the same), its x axis along the body's principal axis (the
direction of largest spread of the centres), pointing to the head; z along the least
spread (the normal of the plane a planar gait's body lies in), pointing up (the head's z
side); y = z x x. It moves with the body, not with the swinging head, so odometry and
cameras can refer to it. When the centres lie on a line (a straight snake), the plane is
undefined and z is the head's z made perpendicular to x. A body as wide as long (a circle)
has no principal axis; the frame then follows whatever direction the decomposition gives.
"""

import math
import typing
import xml.etree.ElementTree as ET

import numpy as np

from snake_common import quaternion

Transform = tuple[str, str, tuple[float, float, float], tuple[float, float, float, float]]

_LINE_RATIO = 1e-6     # second spread / first below this: the centres lie on a line
_EYE = np.eye(3)


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    # URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _homogeneous(r: np.ndarray, p: typing.Sequence[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = p
    return m


def _floats(text: typing.Optional[str], n: int = 3) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split()) if text else (0.0,) * n


def _attr(e: typing.Optional[ET.Element], key: str, where: str) -> str:
    value = None if e is None else e.get(key)
    if value is None:
        raise ValueError(f'the URDF has {where} without its {key}')
    return value


def _sub_attr(e: ET.Element, tag: str, key: str) -> typing.Optional[str]:
    child = e.find(tag)
    return None if child is None else child.get(key)


class _Joint(typing.NamedTuple):
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray       # 4x4, parent -> joint frame at angle 0
    axis: tuple[float, float, float]    # unit
    xyz: tuple[float, float, float]     # the origin's translation, m
    quat: tuple[float, float, float, float]   # the origin's rotation
    cross: np.ndarray        # Rodrigues' K (cross-product matrix of the axis), 3x3
    outer: np.ndarray        # axis axis^T, 3x3


class Chain:
    """The joints of a URDF (a string, as snake_description.urdf.build_urdf writes it)."""

    def __init__(self, urdf: str, segment_links: typing.Sequence[str] = ()) -> None:
        """
        Parse urdf; segment_links: the links whose centres make the virtual chassis.

        Default: every link named segment_<k>. Raises ValueError for a URDF that is not one
        tree or names a joint type other than fixed, revolute or continuous.
        """
        root = ET.fromstring(urdf)
        self.joints: list[_Joint] = []
        for e in root.findall('joint'):     # direct children only (not ros2_control's)
            name = _attr(e, 'name', 'a joint')
            kind = e.get('type', '')
            if kind not in ('fixed', 'revolute', 'continuous'):
                raise ValueError(f'joint {name!r}: type {kind!r} is not supported '
                                 '(fixed, revolute, continuous)')
            xyz = _floats(_sub_attr(e, 'origin', 'xyz'))
            rpy = _floats(_sub_attr(e, 'origin', 'rpy'))
            a = np.array(_floats(_sub_attr(e, 'axis', 'xyz') or '1 0 0'))
            x, y, z = (float(v) for v in a / np.linalg.norm(a))
            rot = _rpy_matrix(*rpy)
            self.joints.append(_Joint(
                name, kind, _attr(e.find('parent'), 'link', f'joint {name!r}: a parent'),
                _attr(e.find('child'), 'link', f'joint {name!r}: a child'),
                _homogeneous(rot, xyz), (x, y, z), (xyz[0], xyz[1], xyz[2]),
                quaternion.from_matrix(rot),
                np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]),
                np.outer((x, y, z), (x, y, z))))
        links = [_attr(e, 'name', 'a link') for e in root.findall('link')]
        children = {j.child for j in self.joints}
        roots = [n for n in links if n not in children]
        if len(roots) != 1 or len(children) != len(self.joints):
            raise ValueError(f'the URDF is not one tree (roots {roots})')
        self.root = roots[0]
        self.centres: dict[str, np.ndarray] = {}
        for e in root.findall('link'):
            if e.find('inertial') is not None:
                self.centres[_attr(e, 'name', 'a link')] = np.array(
                    _floats(_sub_attr(e, 'inertial/origin', 'xyz')))
        self.segment_links = list(segment_links) or sorted(
            (n for n in links if n.startswith('segment_')), key=lambda n: int(n.split('_')[1]))
        # Parents before children, so that one pass composes the tree.
        order, known, todo = [], {self.root}, list(self.joints)
        while todo:
            ready = [j for j in todo if j.parent in known]
            if not ready:
                raise ValueError('the URDF is not one tree (a joint hangs from nowhere)')
            for j in ready:
                order.append(j)
                known.add(j.child)
                todo.remove(j)
        self.joints = order
        self.moving_names = [j.name for j in order if j.kind != 'fixed']

    @property
    def fixed(self) -> list[Transform]:
        """Return (parent, child, xyz m, quat xyzw) of every fixed joint (/tf_static)."""
        return [(j.parent, j.child, j.xyz, j.quat) for j in self.joints if j.kind == 'fixed']

    def _local(self, j: _Joint, positions: typing.Mapping[str, float]) -> np.ndarray:
        if j.kind == 'fixed':
            return j.origin
        angle = float(positions.get(j.name, 0.0))
        c, s = math.cos(angle), math.sin(angle)
        m = j.origin.copy()     # Rodrigues: R = c I + s K + (1 - c) a a^T
        m[:3, :3] = j.origin[:3, :3] @ (c * _EYE + s * j.cross + (1.0 - c) * j.outer)
        return m

    def moving_transforms(self, positions: typing.Mapping[str, float]) -> list[Transform]:
        """Return (parent, child, xyz, quat) of every revolute joint at positions (rad)."""
        return [(j.parent, j.child, j.xyz, quaternion.multiply(
            j.quat, quaternion.from_axis_angle(j.axis, float(positions.get(j.name, 0.0)))))
            for j in self.joints if j.kind != 'fixed']

    def link_poses(self, positions: typing.Mapping[str, float]) -> dict[str, np.ndarray]:
        """Return every link's 4x4 pose in the root's frame at joint positions (rad, by name)."""
        poses: dict[str, np.ndarray] = {self.root: np.eye(4)}
        for j in self.joints:
            poses[j.child] = poses[j.parent] @ self._local(j, positions)
        return poses

    def segment_centres(self, positions: typing.Mapping[str, float]) -> np.ndarray:
        """Return the segments' centres (n x 3, m) in the root's frame at positions."""
        poses = self.link_poses(positions)
        return np.array([(poses[n] @ np.append(self.centres.get(n, np.zeros(3)), 1.0))[:3]
                         for n in self.segment_links])

    def virtual_chassis(self, positions: typing.Mapping[str, float]
                        ) -> tuple[tuple[float, ...], tuple[float, float, float, float]]:
        """Return (xyz m, quat xyzw) of the virtual chassis in the root's frame at positions."""
        centres = self.segment_centres(positions)
        origin, r = virtual_chassis(centres, np.array([0.0, 0.0, 1.0]))
        return tuple(float(v) for v in origin), quaternion.from_matrix(r)


def virtual_chassis(points: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (origin, R) of the virtual chassis of the segment centres points (n x 3, m).

    points[0] is the head's, up the head's z axis, both in one frame; R's columns are the
    chassis' x, y, z axes in that frame (module docstring). Raises ValueError for fewer than
    two points or non-finite ones.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[0] < 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f'virtual_chassis needs two or more finite 3-D points, not {p!r}')
    origin = p.mean(axis=0)
    _u, s, vt = np.linalg.svd(p - origin, full_matrices=True)
    x = vt[0]
    # Towards the head: the head's centre lies on the positive side (head minus tail as a
    # fallback for a head at the mean along x, which a real body never is).
    side = float(np.dot(p[0] - origin, x)) or float(np.dot(p[0] - p[-1], x))
    if side < 0.0:
        x = -x
    up = np.asarray(up, dtype=float)
    if s.size < 2 or s[1] <= _LINE_RATIO * s[0]:
        z = up - np.dot(up, x) * x          # a line: the head's up, square to x
        if np.linalg.norm(z) < 1e-9:        # standing on end: any perpendicular
            z = np.cross(x, [1.0, 0.0, 0.0] if abs(x[0]) < 0.9 else [0.0, 1.0, 0.0])
        z = z / np.linalg.norm(z)
    else:
        z = vt[2]
        if np.dot(z, up) < 0.0:
            z = -z
    y = np.cross(z, x)
    return origin, np.column_stack([x, y, z])
