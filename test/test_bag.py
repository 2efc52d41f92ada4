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
snake-sim's rosbag2 is a recording of the nodes: their topics, rates, messages and QoS.

A short in-process run of the ROS pipeline with the realistic profile is written with
snake_sim.replay.bag and read back with rosbags (and with `ros2 bag info` where a Jazzy is
installed at /opt/ros/jazzy).
"""

import collections
import math
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from snake_common.joints import joint_names
from snake_gait.messages import STATE_NAMES
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.params import SimParams
from snake_sim.replay.bag import write_bag
import yaml

pytestmark = pytest.mark.sim
STORE = get_typestore(Stores.ROS2_JAZZY)
DURATION_S = 2.0
CAMERA_HZ = 10.0
JAZZY = pathlib.Path('/opt/ros/jazzy/setup.bash')
HAS_ROS2_BAG = JAZZY.exists() and any(pathlib.Path('/opt/ros/jazzy/lib').glob(
    'python3*/site-packages/ros2bag'))


@pytest.fixture(scope='module')
def run():
    gp = GaitParams.from_winding(math.pi / 3, omega=1.25 * math.pi,
                                 head_correction='kinematic')
    sp = SimParams.profile('realistic', objects=(), camera_width_px=32,
                           camera_height_px=24, camera_rate_hz=CAMERA_HZ)
    return run_episode(gp, sp, DURATION_S, camera=True, pipeline=True, record_topics=True)


@pytest.fixture(scope='module')
def bag(run, tmp_path_factory):
    path = tmp_path_factory.mktemp('bag') / 'bag'
    write_bag(run, path)
    return path


def read(path):
    """Return ({topic: connection}, {topic: [(log time ns, message)]})."""
    out = collections.defaultdict(list)
    with Reader(path) as reader:
        conns = {c.topic: c for c in reader.connections}
        for c, t, raw in reader.messages():
            out[c.topic].append((t, STORE.deserialize_cdr(raw, c.msgtype)))
    return conns, out


def stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_topics_types_qos_and_distro(bag):
    conns, _msgs = read(bag)
    assert {t: c.msgtype for t, c in conns.items()} == {
        '/snake/joint_commands': 'sensor_msgs/msg/JointState',
        '/snake/gait/state': 'sensor_msgs/msg/JointState',
        '/snake/joint_states': 'sensor_msgs/msg/JointState',
        '/snake/odom': 'nav_msgs/msg/Odometry',
        '/snake/body/odom': 'nav_msgs/msg/Odometry',
        '/snake/head/imu': 'sensor_msgs/msg/Imu',
        '/snake/head_camera/image_raw': 'sensor_msgs/msg/Image',
        '/snake/head_camera/camera_info': 'sensor_msgs/msg/CameraInfo',
        '/snake/robot_description': 'std_msgs/msg/String',
        '/tf': 'tf2_msgs/msg/TFMessage',
        '/tf_static': 'tf2_msgs/msg/TFMessage'}
    qos = {t: c.ext.offered_qos_profiles for t, c in conns.items()}
    for latched in ('/tf_static', '/snake/robot_description'):
        assert [q.durability for q in qos[latched]] == [QosDurability.TRANSIENT_LOCAL]
    for sensor in ('/snake/head/imu', '/snake/head_camera/image_raw'):
        assert qos[sensor][0].reliability == QosReliability.BEST_EFFORT
    assert qos['/snake/joint_commands'][0].reliability == QosReliability.RELIABLE
    assert len(qos['/tf']) == 2           # sim_node and robot_state_publisher
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['ros_distro'] == 'jazzy'
    assert info['storage_identifier'] == 'mcap'
    offered = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
               for t in info['topics_with_message_count']}
    assert offered['/tf_static'][0]['durability'] == 'transient_local'


def test_each_topic_at_its_node_s_rate(bag):
    _conns, msgs = read(bag)
    # gait_node: a tick every 20 ms of sim time, exactly (the pipeline's /clock ticks).
    cmd = np.array([stamp_s(m) for _t, m in msgs['/snake/joint_commands']])
    assert np.diff(cmd) == pytest.approx(0.02, abs=1e-6)
    assert cmd[0] == pytest.approx(0.02) and len(cmd) == pytest.approx(50 * DURATION_S, abs=1)
    # sim_node: 50 Hz state, 100 Hz IMU on average, each on a physics step (1/240 s).
    # The IMU's last 30 ms of samples are still on their way (imu_latency_s) at the end.
    for topic, hz, until_s in (('/snake/joint_states', 50.0, DURATION_S),
                               ('/snake/odom', 50.0, DURATION_S),
                               ('/snake/body/odom', 50.0, DURATION_S),
                               ('/snake/head/imu', 100.0, DURATION_S - 0.03)):
        stamps = np.array([stamp_s(m) for _t, m in msgs[topic]])
        assert len(stamps) == pytest.approx(hz * until_s, abs=1.5), topic
        gaps = np.diff(stamps)
        assert gaps.max() <= 1.0 / hz + 1.0 / 240.0 + 1e-6, topic
        assert gaps.min() >= 1.0 / hz - 1.0 / 240.0 - 1e-6, topic
    images = msgs['/snake/head_camera/image_raw']
    assert len(images) == pytest.approx(CAMERA_HZ * DURATION_S, abs=1)
    assert len(msgs['/snake/head_camera/camera_info']) == len(images)
    assert (images[0][1].width, images[0][1].height, images[0][1].encoding) == (32, 24, 'rgb8')


def test_imu_is_the_realistic_one_as_sim_node_sends_it(bag, run):
    _conns, msgs = read(bag)
    imu = msgs['/snake/head/imu']
    sp = run.sim_params
    for log_ns, m in imu[:20]:
        assert m.orientation_covariance[0] == -1.0               # no orientation
        assert (m.orientation.x, m.orientation.w) == (0.0, 0.0)
        var = sp.gyro_noise_rad_s ** 2 + sp.gyro_bias_rad_s ** 2
        assert m.angular_velocity_covariance[0] == pytest.approx(var)
        assert m.header.frame_id == 'head_imu_link'
        # Logged when it reaches the bus, stamped when it was taken.
        assert log_ns * 1e-9 - stamp_s(m) == pytest.approx(sp.imu_latency_s, abs=1e-6)
    # The gyro reads the head's yaw rate plus the bias (and noise): not the ideal rate.
    s = run.series
    stamps = np.array([stamp_s(m) for _t, m in imu])
    ideal = np.interp(stamps, s['t'], s['imu_angvel'][:, 2])
    measured = np.array([m.angular_velocity.z for _t, m in imu])
    assert np.mean(measured - ideal) == pytest.approx(sp.gyro_bias_rad_s, abs=0.005)


def test_gait_state_and_joint_commands_carry_gait_node_s_names(bag, run):
    _conns, msgs = read(bag)
    state = msgs['/snake/gait/state']
    assert all(list(m.name) == list(STATE_NAMES) for _t, m in state)
    assert len(STATE_NAMES) == 8
    cmd = msgs['/snake/joint_commands']
    assert list(cmd[-1][1].name) == joint_names(9)
    assert len(cmd[-1][1].velocity) == len(joint_names(9))
    # The commands are the gait's: the last one's joint 1 target is the tick's output.
    t_last, out = run.topics.gait[-1]
    assert stamp_s(cmd[-1][1]) == pytest.approx(t_last)
    assert list(cmd[-1][1].position) == pytest.approx(list(out.positions))
    omega = dict(zip(state[-1][1].name, state[-1][1].position))['omega']
    assert omega == pytest.approx(out.omega)


def test_tf_static_tf_and_description_make_one_tree_rviz_can_draw(bag):
    _conns, msgs = read(bag)
    urdf = msgs['/snake/robot_description'][0][1].data
    links = {e.get('name') for e in ET.fromstring(urdf).findall('link')}
    parent = {}
    for _t, m in msgs['/tf_static']:
        parent.update({tr.child_frame_id: tr.header.frame_id for tr in m.transforms})
    last_stamp = {}
    for _t, m in msgs['/tf']:
        for tr in m.transforms:
            parent[tr.child_frame_id] = tr.header.frame_id
            last_stamp[tr.child_frame_id] = stamp_s(tr)
    assert parent['base_link'] == 'odom' and parent['virtual_chassis'] == 'base_link'
    for link in links | {'virtual_chassis'}:
        frame, hops = link, 0
        while frame != 'odom':
            assert frame in parent, f'{link}: no transform to odom (stops at {frame})'
            frame, hops = parent[frame], hops + 1
            assert hops < 100
    # The moving joints' transforms come at joint_states' stamps (robot_state_publisher).
    js = msgs['/snake/joint_states'][-1][1]
    assert last_stamp['segment_9'] == pytest.approx(stamp_s(js))


def test_zstd_compression_reads_back_the_same(run, tmp_path, bag):
    path = tmp_path / 'zstd'
    write_bag(run, path, compression='zstd')
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert (info['compression_format'], info['compression_mode']) == ('zstd', 'message')
    _c, plain = read(bag)
    _c, packed = read(path)
    assert {t: len(v) for t, v in packed.items()} == {t: len(v) for t, v in plain.items()}
    assert packed['/snake/odom'][-1][1].pose.pose.position.x == pytest.approx(
        plain['/snake/odom'][-1][1].pose.pose.position.x)
    with pytest.raises(ValueError, match="compression = 'lz4' is not allowed"):
        write_bag(run, tmp_path / 'x', compression='lz4')


def test_a_run_whose_gait_steps_every_physics_step_records_gait_node_s_rate(tmp_path):
    # In process without --pipeline the gait runs at 240 Hz; gait_node would send 50 Hz.
    res = run_episode(GaitParams(), SimParams(objects=()), 1.0, record_topics=True)
    assert res.topics.sampled_gait
    write_bag(res, tmp_path / 'bag')
    _c, msgs = read(tmp_path / 'bag')
    stamps = np.array([stamp_s(m) for _t, m in msgs['/snake/joint_commands']])
    assert len(stamps) == pytest.approx(50, abs=1)
    assert np.diff(stamps).max() <= 0.02 + 1.0 / 240.0 + 1e-6
    assert len(msgs['/snake/gait/state']) == len(stamps)


def test_a_run_without_topics_says_how_to_get_them(tmp_path):
    res = run_episode(GaitParams(), SimParams(objects=()), 0.1)
    with pytest.raises(ValueError, match='record_topics=True'):
        write_bag(res, tmp_path / 'bag')


def _ros2(*args):
    # The system's Jazzy in a clean shell: its Python, not this venv's.
    env = {k: v for k, v in os.environ.items() if not k.startswith(('VIRTUAL_ENV', 'PYTHON'))}
    env['PATH'] = '/usr/bin:/bin'
    cmd = f'source {JAZZY} && ros2 ' + ' '.join(args)
    return subprocess.run(['bash', '-c', cmd], capture_output=True, text=True, env=env,
                          timeout=120)


@pytest.mark.skipif(not HAS_ROS2_BAG, reason='no ROS 2 Jazzy with ros2bag at /opt/ros/jazzy')
@pytest.mark.parametrize('compression', ['none', 'zstd'])
def test_ros2_bag_info_reads_it(run, tmp_path, compression):
    path = tmp_path / compression
    write_bag(run, path, compression=compression)
    res = _ros2('bag', 'info', str(path))
    assert res.returncode == 0, res.stderr
    out = res.stdout
    assert 'mcap' in out
    for topic in ('/snake/joint_commands', '/snake/head/imu', '/tf_static',
                  '/snake/robot_description'):
        assert f'Topic: {topic} ' in out, out
    imu_line = next(line for line in out.splitlines() if 'Topic: /snake/head/imu ' in line)
    count = int(imu_line.split('Count:')[1].split('|')[0])
    assert count == len(read(path)[1]['/snake/head/imu'])
    if compression == 'zstd':
        assert 'zstd' in out
