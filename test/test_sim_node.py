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

"""sim_node in-process with real rclpy: commands in; joint states, odom, IMU, camera out."""

import math

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState

from snake_common.joints import joint_names
from snake_gait.commands import JointCommandRejected, parse_joint_targets
from snake_sim import sim_node

pytestmark = [pytest.mark.ros, pytest.mark.sim]
NAMES = joint_names(9)


def make_node(ros, **overrides):
    base = {'real_time': False, 'scene': 'flat', 'camera_width_px': 32,
            'camera_height_px': 24, 'camera_rate_hz': 10.0}
    base.update(overrides)
    params = [Parameter(k, value=v) for k, v in base.items()]
    return ros.add(sim_node.SimNode(context=ros.context, parameter_overrides=params))


def command(names, positions, velocities=()):
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    msg.velocity = [float(v) for v in velocities]
    return msg


def latest_position(states, name):
    msg = states[-1]
    return msg.position[list(msg.name).index(name)]


def test_commands_in_sensors_out(ros):
    make_node(ros)
    states = ros.listen(JointState, 'joint_states')
    odom = ros.listen(Odometry, 'odom')
    imu = ros.listen(Imu, 'head/imu', qos_profile_sensor_data)
    images = ros.listen(Image, 'head_camera/image_raw', qos_profile_sensor_data)
    infos = ros.listen(CameraInfo, 'head_camera/camera_info', qos_profile_sensor_data)
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.spin_until(lambda: states and odom and imu and images and infos, 10.0)

    assert list(states[-1].name) == NAMES
    assert odom[-1].header.frame_id == 'odom' and odom[-1].child_frame_id == 'base_link'
    assert imu[-1].header.frame_id == 'head_imu_link'
    # At rest on the ground (once settled) the accelerometer reads gravity, up.
    assert ros.spin_until(lambda: len(imu) > 30, 10.0)
    assert imu[-1].linear_acceleration.z == pytest.approx(9.81, abs=0.5)
    img = images[-1]
    assert (img.width, img.height, img.encoding) == (32, 24, 'rgb8')
    pixels = np.frombuffer(bytes(img.data), dtype=np.uint8)
    assert pixels.size == 32 * 24 * 3 and pixels.std() > 5.0   # not a blank frame
    fx = infos[-1].k[0]
    assert fx == pytest.approx(16.0 / math.tan(math.radians(57.8) / 2.0))
    assert infos[-1].p[0] == fx and infos[-1].width == 32

    assert ros.wait_for_subscribers(pub)
    target = [0.4] + [0.0] * (len(NAMES) - 1)
    pub.publish(command(NAMES, target))
    assert ros.spin_until(
        lambda: abs(latest_position(states, 'joint_1_yaw') - 0.4) < 0.02, 10.0)
    # A partial command moves only the joints it names.
    pub.publish(command(['joint_2_yaw'], [-0.3]))
    assert ros.spin_until(
        lambda: abs(latest_position(states, 'joint_2_yaw') + 0.3) < 0.02, 10.0)
    assert abs(latest_position(states, 'joint_1_yaw') - 0.4) < 0.02


def test_bad_commands_are_ignored(ros):
    node = make_node(ros, command_timeout_s=0.0)
    states = ros.listen(JointState, 'joint_states')
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    assert ros.spin_until(lambda: states, 5.0)
    bad = [
        command(NAMES, [0.5] * len(NAMES) + [0.1]),            # wrong length
        command(['joint_1_yaw', 'joint_99_yaw'], [0.5, 0.5]),  # unknown name
        command(['joint_1_yaw'], [float('nan')]),              # NaN
        command(['joint_1_yaw'], [0.5], [0.1, 0.2]),           # velocity length
    ]
    for msg in bad:
        pub.publish(msg)
    assert ros.spin_until(lambda: node._rejected == len(bad), 5.0)
    n = len(states)
    ros.spin_until(lambda: len(states) > n + 20, 5.0)
    assert abs(latest_position(states, 'joint_1_yaw')) < 0.01   # nothing moved
    # A good command after the bad ones still works.
    pub.publish(command(['joint_1_yaw'], [0.5]))
    assert ros.spin_until(
        lambda: abs(latest_position(states, 'joint_1_yaw') - 0.5) < 0.02, 10.0)


def test_holds_pose_when_commands_stop(ros):
    # A slow servo in real time: the joint is still on its way when the commands stop.
    make_node(ros, real_time=True, servo_max_speed_rad_s=0.3, command_timeout_s=0.3,
              camera_enabled=False)
    states = ros.listen(JointState, 'joint_states')
    diags = ros.listen(DiagnosticArray, 'diagnostics')
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    pub.publish(command(['joint_1_yaw'], [1.2]))
    assert ros.spin_until(lambda: any(
        d.status[0].message.startswith('no joint_commands') for d in diags), 6.0)
    held = latest_position(states, 'joint_1_yaw')
    assert 0.02 < held < 0.8   # it stopped well short of the 1.2 rad it was sent to
    ros.spin_for(0.7)
    assert latest_position(states, 'joint_1_yaw') == pytest.approx(held, abs=0.02)


def test_publishes_clock_when_it_owns_time(ros):
    make_node(ros, publish_clock=True, camera_enabled=False)
    clocks = ros.listen(Clock, '/clock')
    states = ros.listen(JointState, 'joint_states')
    assert ros.spin_until(lambda: len(clocks) > 50 and len(states) > 5, 10.0)
    t = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clocks]
    assert all(b > a for a, b in zip(t, t[1:]))
    # Stamps are simulation time (seconds from 0), not the wall clock's epoch time.
    s = states[-1].header.stamp
    stamp = s.sec + s.nanosec * 1e-9
    assert 0.0 < stamp < 1000.0
    assert ros.spin_until(
        lambda: clocks[-1].clock.sec + clocks[-1].clock.nanosec * 1e-9 >= stamp, 5.0)


def test_the_command_rules_sim_node_applies_pure():
    # sim_node's rule set: snake_gait.commands.parse_joint_targets.
    index = {n: i for i, n in enumerate(NAMES)}
    assert parse_joint_targets(['joint_1_yaw'], [0.1], [], index).positions == [0.1]
    for names, positions, text in ((['x'], [0.1], 'unknown'),
                                   (['joint_1_yaw'], [math.inf], 'inf'),
                                   (['joint_1_yaw'], [], 'positions'),
                                   (['joint_1_yaw'] * 2, [0, 0], 'more than once')):
        with pytest.raises(JointCommandRejected, match=text):
            parse_joint_targets(names, positions, [], index)


def test_parameter_file_matches_the_declared_parameters(ros):
    # config/sim.yaml loads without a type error, and every key is a declared parameter.
    import pathlib
    import yaml
    path = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'sim.yaml'
    values = yaml.safe_load(path.read_text())['/**/sim_node']['ros__parameters']
    values.update({'real_time': False, 'camera_enabled': False})
    node = make_node(ros, **values)
    for name, value in values.items():
        assert node.get_parameter(name).value == value, name
    assert node.describe_parameters(['servo_max_speed_rad_s'])[0].read_only
    assert node.get_parameter('n_segments').value == 9


def test_gait_node_drives_the_simulated_snake_forward(ros):
    # The two nodes talk only through joint_commands, as the interface spec says.
    from snake_gait.gait_node import GaitNode
    params = [Parameter('omega', value=1.25 * math.pi), Parameter('alpha', value=0.7163),
              Parameter('head_correction', value='kinematic'),
              Parameter('omega_accel_rad_s2', value=10.0),
              Parameter('alpha_rate_rad_s', value=2.0), Parameter('command_timeout_s', value=0.0)]
    ros.add(GaitNode(context=ros.context, parameter_overrides=params))
    make_node(ros, real_time=True, camera_enabled=False)
    odom = ros.listen(Odometry, 'odom')
    assert ros.spin_until(lambda: odom, 5.0)
    x0 = odom[-1].pose.pose.position.x
    assert ros.spin_until(lambda: odom[-1].pose.pose.position.x - x0 > 0.3, 8.0)


def test_the_report_says_how_much_sim_time_a_real_time_run_dropped(ros, tmp_path):
    # A real-time run whose physics fell behind by more than MAX_BACKLOG_S skips sim time
    # (the servos jump to the board's targets): report.json says so, so that a starved run
    # is not taken for the real-time path it stands for.
    import json
    from rclpy.duration import Duration
    report = tmp_path / 'report.json'
    node = make_node(ros, real_time=True, report_path=str(report), report_warmup_s=0.0)
    node._tick()
    before = node._behind_s          # a slow start on a loaded machine may drop some too
    node._wall0 = node._wall.now() - Duration(seconds=1.0)  # as if the process stalled 1 s
    node._sim_at_wall0 = node.sim.time_s
    node._tick()
    node.write_report()
    run = json.loads(report.read_text())['params']['run']
    assert run['dropped_backlog_s'] == node._behind_s
    assert 1.0 - sim_node.MAX_BACKLOG_S - 0.01 <= run['dropped_backlog_s'] - before <= 1.0
