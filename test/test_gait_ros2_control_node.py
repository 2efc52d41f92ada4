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
gait_node's ros2_control outputs and its derived cmd_vel gains, in-process with real rclpy.

Float64MultiArray (forward_command_controller) and JointTrajectory
(joint_trajectory_controller) carry the same targets as joint_commands, in the order of
controller_joints; both are off until a topic is set, also live.
"""

import math

import pytest

pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from geometry_msgs.msg import Twist  # noqa: E402, I100
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_gait.commands import default_cmd_vel_gains  # noqa: E402
from snake_gait.gait_node import GaitNode  # noqa: E402
from snake_gait.ros2_control import controller_order, stream_error  # noqa: E402
from snake_gait.ros2_control import stream_segment  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

ORDER = ['joint_1_pitch', 'joint_1_yaw', 'joint_8_yaw', 'joint_2_yaw']


def make_node(ros, **overrides):
    params = [Parameter(k, value=v) for k, v in overrides.items()]
    return ros.add(GaitNode(context=ros.context, parameter_overrides=params))


def test_off_by_default_then_both_shapes_in_controller_order(ros):
    node = make_node(ros, omega=2.0, alpha=0.5)
    cmds = ros.listen(JointState, 'joint_commands')
    fwd = ros.listen(Float64MultiArray, 'forward_position_controller/commands')
    traj = ros.listen(JointTrajectory, 'joint_trajectory_controller/joint_trajectory')
    assert ros.spin_until(lambda: len(cmds) > 5, 5.0)
    ros.spin_for(0.3)
    assert not fwd and not traj
    assert node.count_publishers('/forward_position_controller/commands') == 0
    assert node.count_publishers('/joint_trajectory_controller/joint_trajectory') == 0
    node.set_parameters([
        Parameter('controller_joints', value=ORDER),
        Parameter('forward_command_topic', value='forward_position_controller/commands'),
        Parameter('trajectory_topic', value='joint_trajectory_controller/joint_trajectory'),
        Parameter('trajectory_stamp_offset_s', value=0.01)])
    assert ros.spin_until(lambda: len(fwd) > 5 and len(traj) > 5, 5.0)
    # Same tick: the newest of each carries the same targets, the trajectory stamped 10 ms
    # late (the controller's one-update lead).
    ros.spin_for(0.0)
    by_stamp = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m for m in cmds}
    t = traj[-1]
    cmd = by_stamp[t.header.stamp.sec * 10**9 + t.header.stamp.nanosec - 10_000_000]
    pos = dict(zip(cmd.name, cmd.position))
    vel = dict(zip(cmd.name, cmd.velocity))
    assert t.joint_names == ORDER
    # A segment: the tick's targets now, and two ticks on along their velocities.
    first, last = t.points
    assert (first.time_from_start.sec, first.time_from_start.nanosec) == (0, 0)
    assert list(first.positions) == pytest.approx([pos[n] for n in ORDER])
    assert list(first.velocities) == pytest.approx([vel[n] for n in ORDER])
    assert any(abs(v) > 0.05 for v in first.velocities)
    assert (last.time_from_start.sec, last.time_from_start.nanosec) == (0, 40_000_000)
    # ... with the curvature of the last two ticks (the one before this segment's).
    prev = traj[-2]
    gap_s = (t.header.stamp.sec - prev.header.stamp.sec +
             (t.header.stamp.nanosec - prev.header.stamp.nanosec) * 1e-9)
    acc = [(v - u) / gap_s for v, u in zip(first.velocities, prev.points[0].velocities)]
    if gap_s > 0.06:     # a tick more than three periods late (a loaded machine): a line
        acc = [0.0] * len(acc)
    else:
        assert any(abs(a) > 0.5 for a in acc)
    assert list(last.positions) == pytest.approx(
        [pos[n] + (vel[n] + 0.02 * a) * 0.04 for n, a in zip(ORDER, acc)])
    assert list(last.velocities) == pytest.approx(
        [v + 0.04 * a for v, a in zip(first.velocities, acc)])
    assert len(fwd[-1].data) == len(ORDER)
    assert any(list(f.data) == pytest.approx([dict(zip(c.name, c.position))[n] for n in ORDER])
               for f in fwd[-3:] for c in cmds[-5:])


def test_a_streamed_segment_stops_at_the_joint_limit():
    now, ahead = stream_segment([0.5, 1.5, -1.5], [1.0, 2.0, -2.0], 0.02, 1.5708)
    assert now == ([0.5, 1.5, -1.5], [1.0, 2.0, -2.0])
    assert ahead[0] == pytest.approx([0.54, 1.5708, -1.5708])
    assert ahead[1] == [1.0, 0.0, 0.0]       # held at the limit, not driven past it
    # A parabola: p + v t + a t^2 / 2 at t = 40 ms, velocity v + a t.
    _now, ahead = stream_segment([0.5], [1.0], 0.02, 1.5708, accelerations=[-10.0])
    assert ahead[0] == pytest.approx([0.5 + 0.04 - 0.5 * 10.0 * 0.04**2])
    assert ahead[1] == pytest.approx([1.0 - 0.4])
    # Nothing faster than the servo: a velocity (or a curvature) the slew-limited positions
    # do not follow (resuming) leaves the segment at the servo's speed.
    now, ahead = stream_segment([0.0, 0.0], [9.0, 1.0], 0.02, 1.5708,
                                accelerations=[0.0, 500.0], max_speed_rad_s=6.0)
    assert now[1] == [6.0, 1.0]
    assert ahead[0] == pytest.approx([0.24, 0.24])
    assert ahead[1] == pytest.approx([6.0, 6.0])


def test_stream_error_measures_how_late_a_sent_command_is():
    tick = {'a': (0.1, 2.0), 'b': (-0.2, -1.0)}
    # The tick's positions sent unchanged 10 ms after it: 10 ms late.
    d, rms = stream_error(1.0, tick, 1.01, {'a': 0.1, 'b': -0.2})
    assert d == pytest.approx(0.01) and rms == pytest.approx(math.sqrt((0.02**2 + 0.01**2) / 2))
    # The tick's target for the send time: on time, no error.
    d, rms = stream_error(1.0, tick, 1.01, {'a': 0.12, 'b': -0.21})
    assert d == pytest.approx(0.0, abs=1e-12) and rms == pytest.approx(0.0, abs=1e-12)
    assert stream_error(1.0, {'a': (0.1, 0.0)}, 1.01, {'a': 0.1}) is None   # nothing moves


def test_controller_joints_refused_with_the_name():
    with pytest.raises(ValueError, match="'joint_9_yaw' is not a joint"):
        controller_order(['joint_9_yaw'], ['joint_1_yaw'])
    with pytest.raises(ValueError, match='listed twice'):
        controller_order(['joint_1_yaw', 'joint_1_yaw'], ['joint_1_yaw'])
    assert controller_order([], ['a', 'b']) == [0, 1]


def test_live_bad_controller_joints_is_refused(ros):
    node = make_node(ros)
    result = node.set_parameters([Parameter('controller_joints', value=['nope'])])[0]
    assert not result.successful and 'nope' in result.reason


@pytest.mark.parametrize('n_segments,spacing', [(9, 0.11), (5, 0.2)])
def test_cmd_vel_gains_derived_from_size(ros, n_segments, spacing):
    make_node(ros, n_segments=n_segments, spacing_m=spacing, omega_accel_rad_s2=1000.0,
              gamma_rate_rad_s=100.0)
    state = ros.listen(JointState, 'gait/state')
    pub = ros.publisher(Twist, 'cmd_vel')
    assert ros.wait_for_subscribers(pub)
    msg = Twist()
    msg.linear.x = 0.1
    msg.angular.z = 0.2

    def omega_gamma():
        if not state:
            return None
        s = dict(zip(state[-1].name, state[-1].position))
        return s['omega'], s['gamma']
    og, gg = default_cmd_vel_gains(n_segments, spacing)
    # body length n * spacing: a longer snake needs a slower wave for the same speed
    assert og == pytest.approx(2 * math.pi / (0.7 * n_segments * spacing))

    def reached():
        pub.publish(msg)
        v = omega_gamma()
        return v is not None and v[0] == pytest.approx(0.1 * og, rel=1e-3) and \
            v[1] == pytest.approx(0.2 * gg, rel=1e-3)
    assert ros.spin_until(reached, 5.0), omega_gamma()
