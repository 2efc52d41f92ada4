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
sim_node's body frame, its messages against the bag's, and sim_node without rosbags.

TF odom -> base_link -> virtual_chassis and body/odom against the URDF's kinematics; the
node's head/imu against the bag's; a sim_node that runs where rosbags is not installed.
"""

import subprocess
import sys

from nav_msgs.msg import Odometry
from node_process import run_until
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from snake_common import quaternion
from snake_gait.messages import rosbags_types
from snake_sim import messages
from snake_sim.physics.params import profile_values, SimParams
from snake_sim.physics.sensors import ImuModel, ImuSample
from test_sim_node import make_node

pytestmark = [pytest.mark.ros, pytest.mark.sim]


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def bent_node(ros):
    """Start a sim_node and command every yaw joint to +0.2 rad (bent left all along)."""
    node = make_node(ros, camera_enabled=False, publish_clock=True)
    pub = ros.publisher(JointState, 'joint_commands')
    names = list(node.sim.joint_names)
    assert ros.wait_for_subscribers(pub)
    pub.publish(JointState(name=names,
                           position=[0.2 if n.endswith('yaw') else 0.0 for n in names]))
    return node


def yaw_of(q):
    return quaternion.yaw(q.x, q.y, q.z, q.w)


def test_body_odom_is_the_virtual_chassis_of_the_body(ros):
    states = ros.listen(JointState, 'joint_states')
    heads = ros.listen(Odometry, 'odom')
    bodies = ros.listen(Odometry, 'body/odom')
    node = bent_node(ros)
    assert ros.spin_until(lambda: len(bodies) > 40 and len(heads) > 40, 10.0)
    js = {stamp_ns(m): m for m in states}
    head = {stamp_ns(m): m for m in heads}
    body = next(m for m in reversed(bodies) if stamp_ns(m) in js and stamp_ns(m) in head)
    assert body.header.frame_id == 'odom' and body.child_frame_id == 'virtual_chassis'
    # The true segment positions' chassis, and the one the joint angles give from the
    # head's pose (what the robot can compute), agree to the joints' compliance.
    j = js[stamp_ns(body)]
    xyz, q = messages.ros_chain(node.sim_params).virtual_chassis(dict(zip(j.name, j.position)))
    h = head[stamp_ns(body)].pose.pose
    assert yaw_of(body.pose.pose.orientation) == pytest.approx(
        yaw_of(h.orientation) + quaternion.yaw(*q), abs=0.05)
    r = quaternion.matrix((h.orientation.x, h.orientation.y, h.orientation.z,
                           h.orientation.w))
    p = body.pose.pose.position
    expected = r @ xyz + [h.position.x, h.position.y, h.position.z]
    assert (p.x, p.y, p.z) == pytest.approx(tuple(expected), abs=0.01)
    # Bent left all along: the body lies behind the head and to its left, turned right.
    assert xyz[0] < -0.3 and xyz[1] > 0.15 and quaternion.yaw(*q) < -0.6


def test_tf_carries_the_body_frame_from_the_measured_joint_angles(ros):
    tf2_msgs = pytest.importorskip('tf2_msgs.msg', reason='tf2_msgs is not installed (PyPI)')
    tfs = ros.listen(tf2_msgs.TFMessage, '/tf', 100)
    states = ros.listen(JointState, 'joint_states')
    node = bent_node(ros)
    assert ros.spin_until(lambda: len(states) > 40 and len(tfs) > 40, 10.0)
    by_stamp = {stamp_ns(m): m for m in states}
    tf = next(m for m in reversed(tfs) if stamp_ns(m.transforms[0]) in by_stamp)
    head, body = tf.transforms
    assert (head.header.frame_id, head.child_frame_id) == ('odom', 'base_link')
    assert (body.header.frame_id, body.child_frame_id) == ('base_link', 'virtual_chassis')
    js = by_stamp[stamp_ns(head)]
    xyz, q = messages.ros_chain(node.sim_params).virtual_chassis(dict(zip(js.name,
                                                                          js.position)))
    t = body.transform
    assert (t.translation.x, t.translation.y, t.translation.z) == pytest.approx(xyz)
    assert (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w) == pytest.approx(q)


def test_the_node_s_imu_is_the_bag_s_imu(ros):
    # The realistic profile: no orientation, a noisy biased gyro; the node's message and
    # the bag's (rosbags) one are built alike from the same sample.
    profile = profile_values('realistic')
    node = make_node(ros, camera_enabled=False, **profile)
    got = ros.listen(Imu, 'head/imu', qos_profile_sensor_data)
    assert ros.spin_until(lambda: len(got) > 5, 10.0)
    m = got[-1]
    sp = SimParams(**profile)
    model = ImuModel(sp)
    t_s = stamp_ns(m) * 1e-9
    sample = ImuSample(t_s, t_s + sp.imu_latency_s, None,
                       (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z),
                       (m.linear_acceleration.x, m.linear_acceleration.y,
                        m.linear_acceleration.z))
    from rosbags.typesys import get_typestore, Stores
    bag = messages.imu_message(rosbags_types(get_typestore(Stores.ROS2_JAZZY)), stamp_ns(m),
                               sample, model)
    assert m.header.frame_id == bag.header.frame_id == 'head_imu_link'
    assert list(m.orientation_covariance) == list(bag.orientation_covariance)
    assert m.orientation_covariance[0] == -1.0
    assert list(m.angular_velocity_covariance) == pytest.approx(
        list(bag.angular_velocity_covariance))
    assert m.angular_velocity_covariance[0] == pytest.approx(
        sp.gyro_noise_rad_s ** 2 + sp.gyro_bias_rad_s ** 2)
    assert node.sim_params.imu_orientation == 'absent'


BLOCK_ROSBAGS = """
import importlib.abc, sys


class _NoRosbags(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == 'rosbags' or name.startswith('rosbags.'):
            raise ModuleNotFoundError(f'No module named {name!r} (blocked by the test)')
        return None


sys.meta_path.insert(0, _NoRosbags())
"""


def test_sim_node_runs_where_rosbags_is_not_installed(tmp_path, monkeypatch):
    (tmp_path / 'sitecustomize.py').write_text(BLOCK_ROSBAGS)
    monkeypatch.setenv('PYTHONPATH', str(tmp_path))
    from node_process import node_env
    blocked = subprocess.run([sys.executable, '-c', 'import rosbags'], env=node_env(),
                             capture_output=True, text=True)
    assert blocked.returncode != 0 and 'blocked by the test' in blocked.stderr
    rc, out, running = run_until('snake_sim.sim_node', ['-p', 'real_time:=false',
                                                        '-p', 'camera_enabled:=false'],
                                 tmp_path / 'out.txt', 'sim_node: 9 segments', then_s=1.0)
    assert running, out
    assert rc == 0, out
    assert 'rosbags' not in out and 'Traceback' not in out


def test_the_builders_need_neither_rclpy_nor_rosbags_to_import():
    code = ('import sys; import snake_sim.messages, snake_gait.messages, '
            'snake_sim.evaluation.topics; '
            "bad = [m for m in ('rclpy', 'rosbags') if m in sys.modules]; "
            'sys.exit(bool(bad))')
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0
