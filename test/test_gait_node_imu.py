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

"""gait_node's head/imu input with real rclpy and real sensor_msgs/Imu messages."""

import math

from builtin_interfaces.msg import Time
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState

from snake_gait.gait_node import GaitNode, imu_reading
from snake_gait.loop import imu_sample

NOW = 1000.0


def imu(yaw=0.0, rate=0.0, scale=1.0, quat=None, absent=False, age=0.03):
    msg = Imu()
    x, y, z, w = quat if quat is not None else (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    msg.orientation.x, msg.orientation.y = x * scale, y * scale
    msg.orientation.z, msg.orientation.w = z * scale, w * scale
    if absent:
        msg.orientation_covariance[0] = -1.0
    msg.angular_velocity.z = rate
    stamp = NOW - age
    msg.header.stamp = Time(sec=int(stamp), nanosec=int(round((stamp % 1) * 1e9)))
    return msg


def sample(msg):
    # What gait_node hands its loop for one head/imu message.
    return imu_sample(*imu_reading(msg), NOW, 0.2, 0.01)


def test_orientation_is_normalised_even_with_huge_components():
    for scale in (1.0, 3.0, 1e-100, 1e300):
        t, yaw, rate = sample(imu(0.5, 0.2, scale))
        assert yaw == pytest.approx(0.5, abs=1e-9)
        assert rate == 0.2


def test_bad_orientation_or_gyro_is_refused_with_the_reason():
    assert 'zero norm' in sample(imu(quat=(0.0, 0.0, 0.0, 0.0)))
    assert 'zero norm' in sample(imu(quat=(1e-200, 0.0, 0.0, 0.0)))
    assert 'not finite' in sample(imu(quat=(math.nan, 0.0, 0.0, 1.0)))
    assert 'not finite' in sample(imu(quat=(math.inf, 0.0, 0.0, 1.0)))
    assert 'angular_velocity.z' in sample(imu(rate=math.nan))
    assert 'angular_velocity.z' in sample(imu(rate=-math.inf))


def test_orientation_covariance_minus_one_means_gyro_only():
    # A bare 6-axis IMU: no orientation (its quaternion is all zero), the gyro still counts.
    t, yaw, rate = sample(imu(quat=(0.0, 0.0, 0.0, 0.0), rate=0.3, absent=True))
    assert yaw is None and rate == 0.3


def test_sample_time_is_the_stamp_when_plausible_else_arrival_less_the_latency():
    assert sample(imu(age=0.03))[0] == pytest.approx(
        NOW - 0.03, abs=1e-6)
    for age in (-0.5, 0.25, 1e6):          # future, too old, another clock
        assert sample(imu(age=age))[0] == NOW - 0.01


def test_node_estimates_the_gyro_bias_from_a_gyro_only_imu_and_drops_bad_samples(ros, capfd):
    node = ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('head_correction', value='feedback'), Parameter('omega', value=0.0),
        Parameter('alpha', value=0.0)]))
    pub = ros.publisher(Imu, 'head/imu', qos_profile_sensor_data)
    assert ros.wait_for_subscribers(pub)
    sent = {'n': 0}

    def send():
        now = ros.probe.get_clock().now()
        msg = imu(quat=(0.0, 0.0, 0.0, 0.0), rate=0.02, absent=True)
        msg.header.stamp = now.to_msg()
        k = sent['n']
        sent['n'] += 1
        if k % 10 == 3:
            msg.angular_velocity.z = math.nan          # never reaches the estimate
        if k % 10 == 6:
            msg.orientation_covariance[0] = 0.0        # claims an orientation: a zero one
        pub.publish(msg)

    timer = ros.probe.create_timer(0.01, send)
    assert ros.spin_until(lambda: node._loop.gen.gyro_bias is not None, 8.0)
    ros.probe.destroy_timer(timer)
    assert node._loop.gen.gyro_bias == pytest.approx(0.02, abs=1e-9)
    ros.spin_for(0.2)
    err = capfd.readouterr().err
    assert err.count('gyro bias estimated') == 1
    assert 'angular_velocity.z = nan is not finite' in err
    assert 'zero norm' in err
    # Throttled: about once per 2 s per kind, not once per bad message.
    assert err.count('angular_velocity.z = nan') <= 3


def test_tuned_starts_for_a_ten_segment_snake_and_says_so_once(ros, capfd):
    # No packaged table for 10 segments (there are for 7, 9 and 12).
    node = ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('n_segments', value=10), Parameter('head_correction', value='tuned')]))
    got = []
    ros.probe.create_subscription(JointState, 'joint_commands', got.append, 10)
    assert ros.spin_until(lambda: len(got) >= 20, 5.0)
    assert len(got[-1].position) == 18
    err = capfd.readouterr().err
    assert err.count('using the kinematic correction') == 1
    assert 'n_segments 10' in err and 'snake-tune' in err
    assert node._params.head_correction == 'tuned'
