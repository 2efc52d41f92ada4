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
The seek task's scenes: the thesis's red can, distractors of other colours, a start pose.

    layout = random_layout(seed=3)               # can 2-4 m away, up to 60 deg off heading
    layout = fixed_layout(2.5, math.radians(20)) # or at a given place
    sim = SnakeSim(layout.sim_params(SimParams()))
    bodies = build_seek_scene(sim.client, layout)
    target_bearing_rad(sim, layout.can_xy), target_gap_m(sim, layout.can_xy)

Everything is laid out in the start frame (x ahead of the head, y to its left) and placed in
the world from the start pose, like snake_sim.physics.scene. The distractors stay out of a corridor
along the straight line from the start to the can (they are things to ignore, not
obstacles), some behind and beside the can so the camera sees them next to it.
"""

import dataclasses
import math
import typing

import numpy as np

from snake_common.validation import in_range
from snake_description.urdf import camera_offset
from snake_sim.physics.bullet import pybullet

CAN_DIAMETER_M = 0.066      # the thesis's drink can
CAN_HEIGHT_M = 0.115
CAN_RGBA = (0.8, 0.05, 0.05, 1.0)
DISTANCE_RANGE_M = (2.0, 4.0)
MAX_BEARING_RAD = math.radians(60.0)
# Distractor colours: none near red in hue (orange, pink and purple are left out on purpose:
# they are other targets' colours, not something a red detector should be asked to ignore).
DISTRACTOR_RGBA = ((0.1, 0.6, 0.2, 1.0), (0.15, 0.3, 0.85, 1.0), (0.9, 0.85, 0.1, 1.0),
                   (0.9, 0.9, 0.9, 1.0), (0.1, 0.7, 0.7, 1.0), (0.25, 0.25, 0.25, 1.0))
CORRIDOR_M = 0.6            # distractors keep this far from the start-to-can line
START_AREA_M = 2.0          # the start position is random within +-this, m


@dataclasses.dataclass(frozen=True)
class Distractor:
    """
    An object to ignore, static, in the start frame.

    shape: 'cylinder' (size = (radius, height), m) or 'box' (size = half extents x, y, z, m);
    at (ahead_m, left_m) in the start frame; yaw_rad; colour rgba (0 .. 1).
    """

    shape: str
    ahead_m: float
    left_m: float
    size: tuple
    rgba: tuple
    yaw_rad: float = 0.0


@dataclasses.dataclass(frozen=True)
class SeekLayout:
    """
    A seek scene: the start pose, the can and the distractors.

    can_distance_m: from the camera's start position, m; can_bearing_rad: off the start
    heading, positive left; start_x_m, start_y_m, start_heading_rad: the robot's start pose
    in the world; seed: the seed of random_layout, None for a fixed layout.
    """

    can_distance_m: float
    can_bearing_rad: float
    distractors: tuple = ()
    start_x_m: float = 0.0
    start_y_m: float = 0.0
    start_heading_rad: float = 0.0
    seed: typing.Optional[int] = None

    def __post_init__(self):
        in_range('can_distance_m', self.can_distance_m, 0.2, 50.0, unit='m')
        in_range('can_bearing_rad', self.can_bearing_rad, -math.pi, math.pi, unit='rad')

    @property
    def can_start_frame(self):
        """Return the can's (ahead, left) in the start frame, m (from the head's centre)."""
        cam = camera_offset()[0]
        return (cam + self.can_distance_m * math.cos(self.can_bearing_rad),
                self.can_distance_m * math.sin(self.can_bearing_rad))

    @property
    def start(self):
        """Return the start pose (x, y, yaw) in the world."""
        return (self.start_x_m, self.start_y_m, self.start_heading_rad)

    @property
    def can_xy(self):
        """Return the can's axis in the world, (x, y) m."""
        return place(self.start, *self.can_start_frame)

    def sim_params(self, base):
        """Return base (a SimParams) with this layout's start pose and no other objects."""
        return base.replace(start_x_m=self.start_x_m, start_y_m=self.start_y_m,
                            start_heading_rad=self.start_heading_rad, objects=())

    def to_dict(self):
        """Return the layout as plain data (for report.json)."""
        return {'can_distance_m': self.can_distance_m,
                'can_bearing_deg': math.degrees(self.can_bearing_rad),
                'can_xy_m': list(self.can_xy), 'start': {
                    'x_m': self.start_x_m, 'y_m': self.start_y_m,
                    'heading_deg': math.degrees(self.start_heading_rad)},
                'seed': self.seed,
                'distractors': [dataclasses.asdict(d) for d in self.distractors]}


def place(start, ahead, left):
    """Return the world (x, y) of a point (ahead, left) m in the frame of start (x, y, yaw)."""
    x0, y0, yaw = start
    c, s = math.cos(yaw), math.sin(yaw)
    return x0 + c * ahead - s * left, y0 + s * ahead + c * left


def _corridor_distance(p, a, b):
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def random_distractors(rng, can_ahead_left, n=5):
    """
    Return n distractors (rng: numpy Generator) near the scene, out of the path to the can.

    About half are placed 0.4-1.5 m beyond or beside the can (in view while approaching),
    the rest anywhere within 5 m of the start.
    """
    can = np.asarray(can_ahead_left, dtype=float)
    origin = np.zeros(2)
    out: list[typing.Any] = []
    tries = 0
    while len(out) < n and tries < 1000:
        tries += 1
        if len(out) % 2 == 0:
            r, a = rng.uniform(0.4, 1.5), rng.uniform(-math.pi, math.pi)
            p = can + r * np.array([math.cos(a), math.sin(a)])
        else:
            r, a = rng.uniform(1.5, 5.0), rng.uniform(-math.pi, math.pi)
            p = r * np.array([math.cos(a), math.sin(a)])
        if _corridor_distance(p, origin, can) < CORRIDOR_M or np.linalg.norm(p - can) < 0.4:
            continue
        if any(np.hypot(p[0] - d.ahead_m, p[1] - d.left_m) < 0.3 for d in out):
            continue
        rgba = DISTRACTOR_RGBA[int(rng.integers(len(DISTRACTOR_RGBA)))]
        if rng.uniform() < 0.5:
            size = (float(rng.uniform(0.03, 0.06)), float(rng.uniform(0.1, 0.25)))
            out.append(Distractor('cylinder', float(p[0]), float(p[1]), size, rgba))
        else:
            half = tuple(float(v) for v in rng.uniform(0.04, 0.12, size=3))
            out.append(Distractor('box', float(p[0]), float(p[1]), half, rgba,
                                  float(rng.uniform(-math.pi, math.pi))))
    return tuple(out)


def random_layout(seed, distance_range_m=DISTANCE_RANGE_M, max_bearing_rad=MAX_BEARING_RAD,
                  n_distractors=5):
    """
    Return a seeded random SeekLayout: start pose, can and distractors.

    The can is distance_range_m away (uniform) and up to max_bearing_rad off the start
    heading (uniform, either side); the start position is within +-2 m of the origin and its
    heading uniform (the ground's friction model depends on world heading).
    """
    rng = np.random.default_rng([int(seed), 0x5eec])
    lo, hi = distance_range_m
    d = float(rng.uniform(lo, hi))
    b = float(rng.uniform(-max_bearing_rad, max_bearing_rad))
    sx, sy = (float(v) for v in rng.uniform(-START_AREA_M, START_AREA_M, size=2))
    heading = float(rng.uniform(-math.pi, math.pi))
    base = SeekLayout(d, b)
    distractors = random_distractors(rng, base.can_start_frame, n_distractors)
    return SeekLayout(d, b, distractors, sx, sy, heading, int(seed))


def fixed_layout(distance_m, bearing_rad, distractors=(), start=(0.0, 0.0, 0.0)):
    """Return a SeekLayout with the can at distance_m (m) and bearing_rad (rad, left +)."""
    return SeekLayout(float(distance_m), float(bearing_rad), tuple(distractors),
                      float(start[0]), float(start[1]), float(start[2]))


def build_seek_scene(client, layout):
    """
    Add the can and the distractors to client (a BulletClient); returns {name: [body ids]}.

    Static bodies (mass 0) with contact friction 1, as in snake_sim.physics.scene.
    """
    start = layout.start
    col = client.createCollisionShape(pybullet.GEOM_CYLINDER, radius=CAN_DIAMETER_M / 2.0,
                                      height=CAN_HEIGHT_M)
    vis = client.createVisualShape(pybullet.GEOM_CYLINDER, radius=CAN_DIAMETER_M / 2.0,
                                   length=CAN_HEIGHT_M, rgbaColor=CAN_RGBA)
    x, y = layout.can_xy
    bodies = {'can': [client.createMultiBody(0.0, col, vis, (x, y, CAN_HEIGHT_M / 2.0))],
              'distractors': []}
    for d in layout.distractors:
        x, y = place(start, d.ahead_m, d.left_m)
        if d.shape == 'cylinder':
            r, h = d.size
            col = client.createCollisionShape(pybullet.GEOM_CYLINDER, radius=r, height=h)
            vis = client.createVisualShape(pybullet.GEOM_CYLINDER, radius=r, length=h,
                                           rgbaColor=d.rgba)
            z = h / 2.0
        else:
            col = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=d.size)
            vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=d.size,
                                           rgbaColor=d.rgba)
            z = d.size[2]
        quat = client.getQuaternionFromEuler((0.0, 0.0, start[2] + d.yaw_rad))
        bodies['distractors'].append(client.createMultiBody(0.0, col, vis, (x, y, z), quat))
    for ids in bodies.values():
        for b in ids:
            client.changeDynamics(b, -1, lateralFriction=1.0, spinningFriction=0.0,
                                  rollingFriction=0.0)
    return bodies


def camera_position(sim):
    """Return the head camera's position in the world, m, and its rotation (3x3)."""
    from snake_common.quaternion import matrix
    p = sim.params
    r = matrix(sim.head_quaternion)
    cx, cz = camera_offset(p.segment_length_m, p.segment_height_m)
    return sim.head_position + r @ np.array([cx, 0.0, cz]), r


def target_bearing_rad(sim, xy, height_m=CAN_HEIGHT_M / 2.0):
    """Return the true bearing of the point (x, y, height_m) from the head camera, rad (left +)."""
    eye, r = camera_position(sim)
    local = r.T @ (np.array([xy[0], xy[1], height_m]) - eye)    # x ahead, y left, z up
    return math.atan2(local[1], local[0])


def target_gap_m(sim, xy, radius_m=CAN_DIAMETER_M / 2.0):
    """Return the horizontal distance from the head camera to the can's side, m."""
    eye, _r = camera_position(sim)
    return math.hypot(xy[0] - eye[0], xy[1] - eye[1]) - radius_m
