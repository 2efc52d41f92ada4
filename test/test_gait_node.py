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

"""gait_node in-process with real rclpy: what it publishes for what it is sent."""

import math
import os
import subprocess
import sys

from geometry_msgs.msg import Twist
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.clock import ClockType
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from snake_common.joints import joint_names
from snake_gait.gait_node import GaitNode, STATE_NAMES
from std_msgs.msg import Float64MultiArray


def make_node(ros, **overrides):
    params = [Parameter(k, value=v) for k, v in overrides.items()]
    return ros.add(GaitNode(context=ros.context, parameter_overrides=params))


def state_of(msg):
    return dict(zip(msg.name, msg.position))


def command(names, values):
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in values]
    return msg


def test_publishes_all_joints_at_rate(ros):
    make_node(ros, rate_hz=50.0)
    got = ros.listen(JointState, 'joint_commands')
    assert ros.spin_until(lambda: len(got) >= 3, 5.0)
    first = len(got)
    t0 = ros.probe.get_clock().now()
    ros.spin_for(1.0)
    elapsed = (ros.probe.get_clock().now() - t0).nanoseconds * 1e-9
    rate = (len(got) - first) / elapsed
    assert 40.0 <= rate <= 60.0
    msg = got[-1]
    assert list(msg.name) == joint_names(9)
    assert len(msg.position) == len(msg.velocity) == 16


def send_and_wait(ros, pub, msg, states, predicate, timeout=3.0):
    ros.wait_for_subscribers(pub)
    pub.publish(msg)
    return ros.spin_until(lambda: states and predicate(state_of(states[-1])), timeout)


def test_partial_command_keeps_the_others(ros):
    make_node(ros, omega=0.0, alpha=0.3, gamma=0.0, alpha_rate_rad_s=10.0,
              omega_accel_rad_s2=100.0, gamma_rate_rad_s=10.0)
    states = ros.listen(JointState, 'gait/state')
    pub = ros.publisher(JointState, 'gait/command')
    assert send_and_wait(ros, pub, command(['omega'], [2.0]), states,
                         lambda s: abs(s['omega'] - 2.0) < 1e-9 and abs(s['alpha'] - 0.3) < 1e-9)
    ros.spin_for(0.1)
    assert state_of(states[-1])['alpha'] == pytest.approx(0.3)
    assert send_and_wait(ros, pub, command(['gamma', 'alpha'], [0.1, 0.5]), states,
                         lambda s: abs(s['gamma'] - 0.1) < 1e-9 and abs(s['alpha'] - 0.5) < 1e-9)
    assert state_of(states[-1])['omega'] == pytest.approx(2.0)
    assert list(states[-1].name) == list(STATE_NAMES)


def test_nan_and_unknown_names_are_rejected_targets_stay_continuous(ros):
    make_node(ros, omega=0.0, alpha=0.4, alpha_rate_rad_s=10.0, omega_accel_rad_s2=100.0)
    states = ros.listen(JointState, 'gait/state')
    cmds = ros.listen(JointState, 'joint_commands')
    pub = ros.publisher(JointState, 'gait/command')
    assert send_and_wait(ros, pub, command(['omega'], [3.0]), states,
                         lambda s: abs(s['omega'] - 3.0) < 1e-9)
    for bad in (command(['omega'], [math.nan]), command(['omega', 'alpha'], [1.0]),
                command(['omega', 'speed'], [math.inf, 1.0])):
        pub.publish(bad)
    ros.spin_for(0.3)
    assert state_of(states[-1])['omega'] == pytest.approx(3.0)
    # Unknown names are ignored, known ones still apply.
    assert send_and_wait(ros, pub, command(['speed', 'omega'], [9.0, 1.5]), states,
                         lambda s: abs(s['omega'] - 1.5) < 1e-9)
    n = len(cmds)
    ros.spin_for(0.3)
    bound = 6.0 / 50.0 * 2.5   # max_joint_speed * period, with room for a late tick
    for a, b in zip(cmds[n - 1:-1], cmds[n:]):
        assert max(abs(x - y) for x, y in zip(a.position, b.position)) < bound
        assert all(math.isfinite(x) for x in b.position)


def test_parameter_change_takes_effect_and_bad_ones_are_refused(ros):
    node = make_node(ros, omega=1.0, alpha=0.3, head_correction='off', transition_s=0.0)
    states = ros.listen(JointState, 'gait/state')
    assert ros.spin_until(lambda: len(states) > 0)
    result = node.set_parameters([Parameter('head_correction', value='kinematic')])[0]
    assert result.successful
    assert ros.spin_until(lambda: state_of(states[-1])['correction_g'] == pytest.approx(1.0))
    assert state_of(states[-1])['correction_h'] == pytest.approx(8.5)
    bad = node.set_parameters([Parameter('head_correction', value='bogus')])[0]
    assert not bad.successful and 'bogus' in bad.reason
    combo = node.set_parameters_atomically([Parameter('alpha', value=1.5),
                                            Parameter('gamma', value=0.5)])
    assert not combo.successful and 'alpha + |gamma|' in combo.reason
    assert node.get_parameter('head_correction').value == 'kinematic'
    ro = node.set_parameters([Parameter('n_segments', value=7)])[0]
    assert not ro.successful


def test_parameter_set_through_the_service_like_ros2_param_set(ros):
    make_node(ros, omega=0.0, alpha=0.3, omega_accel_rad_s2=100.0)
    states = ros.listen(JointState, 'gait/state')
    client = ros.probe.create_client(SetParameters, 'gait_node/set_parameters')
    assert client.wait_for_service(timeout_sec=5.0)
    req = SetParameters.Request()
    req.parameters = [Parameter('omega', value=2.5).to_parameter_msg()]
    future = client.call_async(req)
    assert ros.spin_until(future.done)
    assert future.result().results[0].successful
    assert ros.spin_until(lambda: states and abs(state_of(states[-1])['omega'] - 2.5) < 1e-9)


def test_timeout_stops_omega_and_next_command_resumes(ros):
    make_node(ros, omega=0.0, alpha=0.3, command_timeout_s=0.3, omega_accel_rad_s2=20.0,
              alpha_rate_rad_s=10.0)
    states = ros.listen(JointState, 'gait/state')
    pub = ros.publisher(JointState, 'gait/command')
    assert send_and_wait(ros, pub, command(['omega'], [2.0]), states,
                         lambda s: abs(s['omega'] - 2.0) < 1e-9)
    # No more commands: omega ramps to 0 (the shape freezes), within timeout + ramp time.
    assert ros.spin_until(lambda: state_of(states[-1])['omega'] == 0.0, 2.0)
    phase = state_of(states[-1])['phase']
    ros.spin_for(0.2)
    assert state_of(states[-1])['phase'] == pytest.approx(phase)
    assert state_of(states[-1])['alpha'] == pytest.approx(0.3)   # stopped in its shape
    assert send_and_wait(ros, pub, command(['omega'], [1.0]), states,
                         lambda s: s['omega'] > 0.5)


def test_parameter_omega_is_not_subject_to_the_timeout(ros):
    make_node(ros, omega=1.5, alpha=0.3, command_timeout_s=0.2, omega_accel_rad_s2=50.0,
              alpha_rate_rad_s=10.0)
    states = ros.listen(JointState, 'gait/state')
    ros.spin_for(0.8)
    assert state_of(states[-1])['omega'] == pytest.approx(1.5)


def test_cmd_vel_maps_to_omega_and_gamma(ros):
    make_node(ros, alpha=0.3, cmd_vel_omega_gain=10.0, cmd_vel_gamma_gain=0.5,
              omega_accel_rad_s2=100.0, gamma_rate_rad_s=10.0)
    states = ros.listen(JointState, 'gait/state')
    pub = ros.publisher(Twist, 'cmd_vel')
    ros.wait_for_subscribers(pub)
    twist = Twist()
    twist.linear.x = 0.2
    twist.angular.z = 0.4
    pub.publish(twist)
    assert ros.spin_until(lambda: states and abs(state_of(states[-1])['omega'] - 2.0) < 1e-9
                          and abs(state_of(states[-1])['gamma'] - 0.2) < 1e-9)
    twist.angular.z = math.nan
    pub.publish(twist)
    ros.spin_for(0.2)
    assert state_of(states[-1])['gamma'] == pytest.approx(0.2)


def test_use_sim_time_follows_clock(ros):
    make_node(ros, use_sim_time=True, omega=2.0, alpha=0.3, rate_hz=50.0,
              omega_accel_rad_s2=1000.0, alpha_rate_rad_s=100.0)
    states = ros.listen(JointState, 'gait/state')
    clock_pub = ros.publisher(Clock, '/clock')
    ros.wait_for_subscribers(clock_pub)

    def tick_clock(t_s):
        msg = Clock()
        msg.clock.sec = int(t_s)
        msg.clock.nanosec = int(round((t_s - int(t_s)) * 1e9))
        clock_pub.publish(msg)

    t = 100.0
    for _ in range(10):
        t += 0.02
        tick_clock(t)
        ros.spin_for(0.02)
    assert ros.spin_until(lambda: len(states) > 0)
    # Simulated time stands still: the phase must not advance, whatever the wall clock does.
    phase = state_of(states[-1])['phase']
    ros.spin_for(0.5)
    assert state_of(states[-1])['phase'] == pytest.approx(phase)
    # 1 s of simulated time in 20 ms steps advances the phase by omega * 1 s.
    start = state_of(states[-1])['phase']
    for _ in range(50):
        t += 0.02
        tick_clock(t)
        ros.spin_for(0.03)
    ros.spin_for(0.1)
    advanced = (state_of(states[-1])['phase'] - start) % (2 * math.pi)
    assert advanced == pytest.approx(2.0 % (2 * math.pi), abs=0.15)
    assert states[-1].header.stamp.sec >= 100
    assert ros.probe.get_clock().clock_type == ClockType.ROS_TIME


def test_bad_parameter_file_exits_1_with_the_reason(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('gait_node:\n  ros__parameters:\n    alpha: 2.5\n    gamma: 0.5\n')
    env = dict(os.environ)
    proc = subprocess.run(
        [sys.executable, '-m', 'snake_gait.gait_node', '--ros-args', '--params-file', str(bad)],
        env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert 'alpha' in proc.stdout + proc.stderr


def test_wrong_type_in_parameter_file_exits_1_naming_it(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text("gait_node:\n  ros__parameters:\n    omega: 'fast'\n")
    proc = subprocess.run(
        [sys.executable, '-m', 'snake_gait.gait_node', '--ros-args', '--params-file', str(bad)],
        env=dict(os.environ), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert 'omega' in proc.stdout + proc.stderr


def test_a_command_path_report_sends_the_commands_ahead(ros):
    # driver_node's report on actuation/timing (latched): frames act 40 ms after they are
    # sent, 50 frames/s. From then on joint_commands are stamped 40 ms + a tick + 5 ms after
    # the tick that computed them (gait/state keeps the tick's stamp).
    make_node(ros, rate_hz=50.0)
    cmds = ros.listen(JointState, 'joint_commands')
    states = ros.listen(JointState, 'gait/state')
    assert ros.spin_until(lambda: len(cmds) >= 2 and len(states) >= 2, 5.0)

    def stamp(m):
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
    assert stamp(cmds[-1]) - stamp(states[-1]) in (0, -20_000_000, 20_000_000)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = ros.publisher(Float64MultiArray, 'actuation/timing', latched)
    pub.publish(Float64MultiArray(data=[0.04, 0.02]))

    def ahead():
        by_stamp = {stamp(m) for m in states[-5:]}
        return any(stamp(c) - 65_000_000 in by_stamp for c in cmds[-5:])
    assert ros.spin_until(ahead, 5.0)
