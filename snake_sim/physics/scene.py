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
Scenes: a textured flat plane and the optional objects, placed ahead of the start pose.

Objects are laid out in the start frame (x ahead of the head, y to its left), so a scene
looks the same to the robot whatever its start heading in the world.
"""

import math
import os
import tempfile
import typing

import pybullet_data

from snake_sim.physics.bullet import pybullet

# The thesis's row of six cubes across the view, far ahead (its camera test).
CUBE_SIZE_M = 0.4
CUBES_AHEAD_M = 10.0
CUBE_PITCH_M = 1.0
CUBE_COLOURS = ((0.9, 0.1, 0.1, 1), (0.95, 0.6, 0.1, 1), (0.9, 0.9, 0.1, 1),
                (0.1, 0.7, 0.2, 1), (0.1, 0.3, 0.9, 1), (0.6, 0.1, 0.8, 1))
# Two drink cans 0.5 m apart (centre to centre), ahead.
CAN_RADIUS_M = 0.033
CAN_HEIGHT_M = 0.122
CANS_AHEAD_M = 1.5
CANS_APART_M = 0.5
# A low, wide step for the caterpillar gait.
STEP_HEIGHT_M = 0.02
STEP_AHEAD_M = 0.4
STEP_DEPTH_M = 1.0
STEP_WIDTH_M = 2.0
# 'seek': the seek task's red can (snake_sim.physics.seek_scene) at (distance m, bearing deg left)
# from the start camera, with distractors from this seed, for sim_node (sim.launch.py
# seek:=true).
SEEK_SCENE = {'can_distance_m': 2.5, 'can_bearing_deg': 20.0, 'distractor_seed': 12,
              'n_distractors': 4}

Pose = tuple[float, float, float]     # x m, y m, yaw rad


def _place(start: Pose, ahead: float, left: float) -> tuple[float, float]:
    x0, y0, yaw = start
    c, s = math.cos(yaw), math.sin(yaw)
    return x0 + c * ahead - s * left, y0 + s * ahead + c * left


def _static_box(client: typing.Any, half: typing.Sequence[float],
                pos: typing.Sequence[float], yaw: float, rgba: typing.Sequence[float]) -> int:
    col = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
    vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
    return client.createMultiBody(0.0, col, vis, pos,
                                  client.getQuaternionFromEuler((0.0, 0.0, yaw)))


def _floor_texture(client: typing.Any) -> int:
    """
    Load a checkered floor texture: 8 x 8 squares of 0.25 m, in uneven greys.

    The stock plane maps its texture once per 2 m; uneven greys keep the pattern from
    repeating every square, so phase correlation of camera frames has one clear answer.
    """
    import cv2
    import numpy as np
    rng = np.random.default_rng(7)
    squares = 8
    px = 32
    greys = rng.integers(70, 230, size=(squares, squares))
    board = np.kron(greys, np.ones((px, px))).astype(np.uint8)
    board[::px, :] = 40
    board[:, ::px] = 40
    img = np.stack([np.minimum(255, board.astype(int) + 25).astype(np.uint8), board, board],
                   axis=2)   # BGR: a bluish grey
    with tempfile.TemporaryDirectory(prefix='snake_floor_') as tmp:
        path = os.path.join(tmp, 'floor.png')
        cv2.imwrite(path, img)
        return client.loadTexture(path)


def build_scene(client: typing.Any, objects: typing.Iterable[str] = (),
                start: Pose = (0.0, 0.0, 0.0)) -> dict[str, list[int]]:
    """
    Load the ground plane and the objects into client; returns {name: [body ids]}.

    objects: any of 'cubes', 'cans', 'step', 'seek'; start: (x, y, yaw) of the robot's start pose.
    Their contact friction is 1: Bullet multiplies the two bodies' coefficients, so the
    robot's own links decide the friction of every contact.
    """
    # A true plane collides far more cheaply than plane.urdf's 200 m box (box-box contacts
    # gave four corner points per segment and tripled the step time); the visual is the
    # stock checkered plane, which the camera needs for texture.
    col = client.createCollisionShape(pybullet.GEOM_PLANE)
    vis = client.createVisualShape(
        pybullet.GEOM_MESH, fileName=os.path.join(pybullet_data.getDataPath(), 'plane100.obj'))
    plane = client.createMultiBody(0.0, col, vis)
    client.changeVisualShape(plane, -1, textureUniqueId=_floor_texture(client),
                             rgbaColor=(1, 1, 1, 1))
    bodies = {'plane': [plane]}
    yaw = start[2]
    if 'cubes' in objects:
        half = [CUBE_SIZE_M / 2.0] * 3
        bodies['cubes'] = []
        for i, rgba in enumerate(CUBE_COLOURS):
            left = (i - (len(CUBE_COLOURS) - 1) / 2.0) * CUBE_PITCH_M
            x, y = _place(start, CUBES_AHEAD_M, left)
            bodies['cubes'].append(
                _static_box(client, half, (x, y, CUBE_SIZE_M / 2.0), yaw, rgba))
    if 'cans' in objects:
        col = client.createCollisionShape(pybullet.GEOM_CYLINDER, radius=CAN_RADIUS_M,
                                          height=CAN_HEIGHT_M)
        vis = client.createVisualShape(pybullet.GEOM_CYLINDER, radius=CAN_RADIUS_M,
                                       length=CAN_HEIGHT_M, rgbaColor=(0.8, 0.8, 0.85, 1))
        bodies['cans'] = []
        for left in (CANS_APART_M / 2.0, -CANS_APART_M / 2.0):
            x, y = _place(start, CANS_AHEAD_M, left)
            bodies['cans'].append(client.createMultiBody(0.0, col, vis,
                                                         (x, y, CAN_HEIGHT_M / 2.0)))
    if 'step' in objects:
        x, y = _place(start, STEP_AHEAD_M + STEP_DEPTH_M / 2.0, 0.0)
        bodies['step'] = [_static_box(
            client, (STEP_DEPTH_M / 2.0, STEP_WIDTH_M / 2.0, STEP_HEIGHT_M / 2.0),
            (x, y, STEP_HEIGHT_M / 2.0), yaw, (0.55, 0.5, 0.45, 1))]
    if 'seek' in objects:
        bodies.update(_seek_bodies(client, start))
    for ids in bodies.values():
        for b in ids:
            client.changeDynamics(b, -1, lateralFriction=1.0,
                                  spinningFriction=0.0, rollingFriction=0.0)
    return bodies


def seek_layout(start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> typing.Any:
    """Return the SeekLayout of the 'seek' scene object (SEEK_SCENE) from start (x, y, yaw)."""
    import numpy as np
    from snake_sim.physics.seek_scene import fixed_layout, random_distractors
    c = SEEK_SCENE
    bearing = math.radians(c['can_bearing_deg'])
    can = fixed_layout(c['can_distance_m'], bearing).can_start_frame
    distractors = random_distractors(np.random.default_rng(int(c['distractor_seed'])), can,
                                     c['n_distractors'])
    return fixed_layout(c['can_distance_m'], bearing, distractors, start)


def _seek_bodies(client: typing.Any,
                 start: tuple[float, float, float]) -> dict[str, list[int]]:
    from snake_sim.physics.seek_scene import build_seek_scene
    return build_seek_scene(client, seek_layout(start))
