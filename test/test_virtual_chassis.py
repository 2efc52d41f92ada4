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

"""The inertia-free root link, the URDF's kinematics and the virtual chassis (pure, sim)."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from snake_common import quaternion
from snake_common.joints import joint_names
from snake_description.kinematics import Chain, virtual_chassis
from snake_description.urdf import build_urdf
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.params import SimParams

SPACING = 0.11


def test_the_root_link_has_no_inertia_and_pybullet_s_version_has_no_root():
    root = ET.fromstring(build_urdf(9))
    links = {e.get('name'): e for e in root.findall('link')}
    children = {j.find('child').get('link') for j in root.findall('joint')}
    assert set(links) - children == {'base_link'}
    assert links['base_link'].find('inertial') is None        # what KDL asks for
    assert links['segment_1'].find('inertial') is not None    # the head weighs its share
    base = next(j for j in root.findall('joint') if j.get('name') == 'base_joint')
    assert base.get('type') == 'fixed' and base.find('child').get('link') == 'segment_1'
    sim = ET.fromstring(build_urdf(9, sensor_frames=False, root_link=False))
    sim_links = [e.get('name') for e in sim.findall('link')]
    # PyBullet's base is the first link: the head, with its mass (a massless base is fixed).
    assert sim_links[0] == 'segment_1' and 'base_link' not in sim_links


def planar_centres(yaws):
    """Segment centres in the head's frame, by hand: each joint turns the rest by -yaw."""
    heading, pos = math.pi, np.zeros(2)       # walking backwards from the head
    out = [pos.copy()]
    for k, q in enumerate(yaws):
        pos = pos + (SPACING / 2.0) * np.array([math.cos(heading), math.sin(heading)])
        heading -= q                          # positive yaw: the part behind turns right
        pos = pos + (SPACING / 2.0) * np.array([math.cos(heading), math.sin(heading)])
        out.append(pos.copy())
    return np.array([[x, y, 0.0] for x, y in out])


def test_segment_centres_follow_the_joint_angles():
    chain = Chain(build_urdf(5, spacing_m=SPACING))
    yaws = [0.3, -0.5, 0.7, 0.2]
    q = {f'joint_{k + 1}_yaw': v for k, v in enumerate(yaws)}
    assert chain.segment_centres(q) == pytest.approx(planar_centres(yaws), abs=1e-9)
    # Positive pitch tips the head down: in its frame the part behind lies below its x axis.
    tipped = chain.segment_centres({'joint_1_pitch': 0.4})
    assert tipped[1] == pytest.approx([-SPACING / 2.0 * (1.0 + math.cos(0.4)), 0.0,
                                       -SPACING / 2.0 * math.sin(0.4)])


def test_a_straight_snake_s_chassis_is_at_its_middle_facing_forward():
    xyz, q = Chain(build_urdf(9)).virtual_chassis({})
    assert xyz == pytest.approx((-4 * SPACING, 0.0, 0.0))
    assert q == pytest.approx((0.0, 0.0, 0.0, 1.0))


def test_the_chassis_is_the_mean_with_the_principal_axis_to_the_head():
    yaws = [0.6 * math.sin(0.8 * k) for k in range(1, 9)]
    chain = Chain(build_urdf(9))
    xyz, q = chain.virtual_chassis({f'joint_{k}_yaw': v for k, v in enumerate(yaws, 1)})
    pts = planar_centres(yaws)
    assert xyz == pytest.approx(tuple(pts.mean(axis=0)), abs=1e-9)
    r = quaternion.matrix(q)
    x, z = r[:, 0], r[:, 2]
    assert z == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)     # a planar body: its plane's normal
    assert np.dot(pts[0] - pts.mean(axis=0), x) > 0.0          # towards the head
    spread = pts - pts.mean(axis=0)
    best = np.var(spread @ x)
    for angle in np.linspace(0.0, math.pi, 37):                # no direction spreads more
        d = np.array([math.cos(angle), math.sin(angle), 0.0])
        assert np.var(spread @ d) <= best + 1e-12


def test_the_chassis_moves_with_the_body_not_with_the_points_frame():
    rng = np.random.default_rng(4)
    pts = np.cumsum(rng.normal(size=(9, 3)) * [0.1, 0.03, 0.01], axis=0)
    o1, r1 = virtual_chassis(pts, np.array([0.0, 0.0, 1.0]))
    rot = quaternion.matrix(quaternion.unit(0.1, -0.2, 0.7, 0.6))
    shift = np.array([1.0, -2.0, 0.5])
    o2, r2 = virtual_chassis(pts @ rot.T + shift, rot @ [0.0, 0.0, 1.0])
    assert o2 == pytest.approx(rot @ o1 + shift)
    assert r2 == pytest.approx(rot @ r1, abs=1e-9)
    assert np.linalg.det(r1) == pytest.approx(1.0)


@pytest.mark.parametrize('points', [np.zeros((1, 3)), np.full((3, 3), np.nan), np.zeros(3)])
def test_bad_points_are_refused(points):
    with pytest.raises(ValueError, match='two or more finite 3-D points'):
        virtual_chassis(points, np.array([0.0, 0.0, 1.0]))


def test_fixed_and_moving_transforms_are_robot_state_publisher_s():
    chain = Chain(build_urdf(3))
    fixed = {(p, c): (xyz, q) for p, c, xyz, q in chain.fixed}
    assert fixed[('base_link', 'segment_1')] == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert ('head_camera_link', 'head_camera_optical_frame') in fixed
    moving = {c: (p, xyz, q) for p, c, xyz, q in chain.moving_transforms({'joint_1_yaw': 0.5})}
    assert set(chain.moving_names) == set(joint_names(3))
    parent, xyz, q = moving['joint_1_link']
    assert parent == 'segment_1' and xyz == pytest.approx((-SPACING / 2.0, 0.0, 0.0))
    assert quaternion.yaw(*q) == pytest.approx(-0.5)           # axis 0 0 -1


@pytest.mark.sim
def test_the_body_frame_swings_far_less_than_the_head():
    # The point of the virtual chassis: odometry and cameras can refer to the body rather
    # than the head. For the thesis gait (one wave on the body) the principal axis still
    # swings with the wave, about a third as far as the head (measured: 0.70 against 2.08
    # rad peak to peak, 1.9 against 4.1 rad/s peak).
    gp = GaitParams.from_winding(math.pi / 3, omega=1.25 * math.pi, head_correction='off')
    res = run_episode(gp, SimParams(objects=()), 6.0, pipeline=True, record_topics=True)
    from snake_sim.messages import body_pose
    t = np.array([s[0] for s in res.topics.state])
    keep = t > 3.0
    head = np.unwrap([quaternion.yaw(*s.head_quaternion) for _t, s in res.topics.state])
    body = np.unwrap([quaternion.yaw(*body_pose(s.segment_positions, s.head_quaternion)[1])
                      for _t, s in res.topics.state])
    head_rate = np.abs(np.diff(head[keep]) / np.diff(t[keep]))
    body_rate = np.abs(np.diff(body[keep]) / np.diff(t[keep]))
    assert head_rate.max() > 1.0                       # the head swings (rad/s)
    assert body_rate.max() < 0.6 * head_rate.max()
    assert np.ptp(body[keep]) < 0.5 * np.ptp(head[keep])
