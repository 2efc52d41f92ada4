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

"""sim_node's sensor model on the wire, sim-owned time in lockstep, and its report.json."""

import json

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from snake_common.joints import joint_names
from snake_gait.gait_node import GaitNode
from snake_sim import sim_node

pytestmark = [pytest.mark.ros, pytest.mark.sim]
NAMES = joint_names(9)


def make_node(ros, **overrides):
    base = {'real_time': False, 'scene': 'flat', 'camera_enabled': False}
    base.update(overrides)
    params = [Parameter(k, value=v) for k, v in base.items()]
    return ros.add(sim_node.SimNode(context=ros.context, parameter_overrides=params))


def seconds(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def stamped_command(t_s, position=0.1):
    msg = JointState()
    msg.header.stamp.sec = int(t_s)
    msg.header.stamp.nanosec = int(round((t_s - int(t_s)) * 1e9))
    msg.name = ['joint_1_yaw']
    msg.position = [position]
    return msg


def test_imu_without_orientation_and_with_a_biased_gyro_says_so(ros):
    make_node(ros, imu_orientation='absent', gyro_bias_rad_s=0.05, gyro_noise_rad_s=0.01,
              imu_rate_hz=50.0)
    imu = ros.listen(Imu, 'head/imu', qos_profile_sensor_data)
    assert ros.spin_until(lambda: len(imu) > 40, 10.0)
    m = imu[-1]
    q = m.orientation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 0.0)
    assert m.orientation_covariance[0] == -1.0
    var = 0.01 ** 2 + 0.05 ** 2
    assert list(m.angular_velocity_covariance) == pytest.approx([var, 0, 0, 0, var, 0, 0, 0,
                                                                 var])
    # The snake lies still: the gyro reads its bias (plus noise).
    mean_z = sum(x.angular_velocity.z for x in imu[-40:]) / 40
    assert mean_z == pytest.approx(0.05, abs=0.01)


def test_lockstep_advances_one_period_per_command_of_the_current_period(ros):
    node = make_node(ros, lockstep=True, publish_clock=True, imu_latency_s=0.03)
    clocks = ros.listen(Clock, '/clock')
    imu = ros.listen(Imu, 'head/imu', qos_profile_sensor_data)
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    # The first period needs no command; then the simulation waits (republishing its clock).
    assert ros.spin_until(lambda: clocks, 5.0)
    ros.spin_for(0.5)
    assert all(seconds(c.clock) == pytest.approx(0.02) for c in clocks)
    assert len(clocks) >= 2
    for k in range(1, 26):
        t = 0.02 * k
        pub.publish(stamped_command(t))
        assert ros.spin_until(lambda: seconds(clocks[-1].clock) >= t + 0.02 - 1e-9, 5.0), k
    assert seconds(clocks[-1].clock) == pytest.approx(0.52)
    # A command stamped in a past period moves the servos but not time.
    pub.publish(stamped_command(0.1, 0.2))
    ros.spin_for(0.3)
    assert seconds(clocks[-1].clock) == pytest.approx(0.52)
    assert node._lock.late == 1 and node._lock.periods == 26
    # IMU stamps are when each sample was taken; 30 ms of latency in sim time: by clock
    # 0.52 the samples up to 0.49 have come, not the later ones.
    stamps = [seconds(m.header.stamp) for m in imu]
    assert max(stamps) == pytest.approx(0.52 - 0.03, abs=0.011)
    assert len(stamps) == pytest.approx(0.49 * 100, abs=2)


def test_lockstep_needs_publish_clock(ros):
    with pytest.raises(ValueError, match='publish_clock'):
        make_node(ros, lockstep=True, publish_clock=False)


def test_gait_node_on_sim_time_ticks_once_per_period_and_the_report_is_written(ros, tmp_path):
    report = tmp_path / 'report.json'
    node = make_node(ros, lockstep=True, publish_clock=True, report_path=str(report),
                     report_warmup_s=4.0, run_duration_s=8.0)
    gait = ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('omega', value=3.927),
        Parameter('alpha', value=0.7163), Parameter('head_correction', value='off'),
        Parameter('command_timeout_s', value=0.0)]))
    assert gait.get_clock().ros_time_is_active
    assert ros.spin_until(lambda: report.exists(), 60.0)
    data = json.loads(report.read_text())
    run = data['params']['run']
    # 8 s at 50 Hz: one command per period, none late (the timer never fired twice); the
    # report is written as the last period's physics ends, before it is counted.
    assert run['lockstep_periods'] == 399
    assert run['commands_received'] == 399
    assert run['lockstep_late_commands'] == 0
    assert data['window']['start_s'] >= 4.0 and data['window']['cycles'] >= 2
    # Off: the head swings at a omega (the thesis gait's 235.6 deg/s), from ground truth.
    assert data['head_yaw_rate_deg_s']['peak'] == pytest.approx(235.6, rel=0.05)
    assert data['head_yaw_rate_deg_s']['peak_unfiltered'] >= data['head_yaw_rate_deg_s'][
        'peak']
    assert node._finished


def test_lockstep_waits_for_a_gait_node_that_starts_late(ros):
    node = make_node(ros, lockstep=True, publish_clock=True)
    clocks = ros.listen(Clock, '/clock')
    ros.spin_for(1.5)
    # No gait yet: time has not moved.
    assert node._lock.periods == 0 and node.sim.time_s == 0.0
    ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('omega', value=3.927),
        Parameter('alpha', value=0.7163), Parameter('command_timeout_s', value=0.0)]))
    assert ros.spin_until(lambda: node._lock.periods >= 50, 20.0)
    assert node._lock.late == 0
    assert seconds(clocks[-1].clock) == pytest.approx(node._lock.clock_ns * 1e-9, abs=0.021)
