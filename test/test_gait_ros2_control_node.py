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
import time

import pytest

pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from geometry_msgs.msg import Twist  # noqa: E402, I100
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_gait.commands import default_cmd_vel_gains  # noqa: E402
from snake_gait.gait_node import GaitNode  # noqa: E402
from snake_gait.ros2_control import controller_order, forward_step  # noqa: E402
from snake_gait.ros2_control import resume_fade, stream_error, stream_segment  # noqa: E402
from snake_gait.ros2_control import STREAM_HORIZON_S  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

ORDER = ['joint_1_pitch', 'joint_1_yaw', 'joint_8_yaw', 'joint_2_yaw']


def make_node(ros, **overrides):
    params = [Parameter(k, value=v) for k, v in overrides.items()]
    return ros.add(GaitNode(context=ros.context, parameter_overrides=params))


def test_off_by_default_then_both_shapes_in_controller_order(ros):
    node = make_node(ros, omega=2.0, alpha=0.5)
    cmds = ros.listen(JointState, 'joint_commands')
    states = ros.listen(JointState, 'gait/state')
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
    omega = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: dict(zip(m.name, m.position))
             for m in states}[cmd.header.stamp.sec * 10**9 + cmd.header.stamp.nanosec]['omega']
    assert omega > 0.5
    pos = dict(zip(cmd.name, cmd.position))
    vel = dict(zip(cmd.name, cmd.velocity))
    assert t.joint_names == ORDER
    # A segment: the tick's targets now, then every two ticks on along their velocities, to
    # STREAM_HORIZON_S.
    first, last = t.points[:2]
    assert (first.time_from_start.sec, first.time_from_start.nanosec) == (0, 0)
    end = t.points[-1].time_from_start
    assert end.sec + end.nanosec * 1e-9 >= STREAM_HORIZON_S
    assert list(first.positions) == pytest.approx([pos[n] for n in ORDER])
    assert list(first.velocities) == pytest.approx([vel[n] for n in ORDER])
    assert any(abs(v) > 0.05 for v in first.velocities)
    assert (last.time_from_start.sec, last.time_from_start.nanosec) == (0, 40_000_000)
    # ... with the curvature of the last two ticks (the one before this segment's), along
    # an oscillation at the gait's omega.
    prev = traj[-2]
    gap_s = (t.header.stamp.sec - prev.header.stamp.sec +
             (t.header.stamp.nanosec - prev.header.stamp.nanosec) * 1e-9)
    acc = [(v - u) / gap_s for v, u in zip(first.velocities, prev.points[0].velocities)]
    if gap_s > 0.06:     # a tick more than three periods late (a loaded machine)
        acc = [-omega**2 * pos[n] for n in ORDER]
    else:
        assert any(abs(a) > 0.5 for a in acc)
    sin, cos = math.sin(omega * 0.04), math.cos(omega * 0.04)
    assert list(last.positions) == pytest.approx(
        [pos[n] + vel[n] * sin / omega + a * (1 - cos) / omega**2 for n, a in zip(ORDER, acc)])
    assert list(last.velocities) == pytest.approx(
        [v * cos + a * sin / omega for v, a in zip(first.velocities, acc)])
    assert len(fwd[-1].data) == len(ORDER)
    assert any(list(f.data) == pytest.approx([dict(zip(c.name, c.position))[n] for n in ORDER])
               for f in fwd[-3:] for c in cmds[-5:])


def test_a_forward_command_moves_no_joint_further_than_the_servo_in_a_tick():
    # The first command goes as it is; then each joint at most 6 rad/s x 20 ms = 0.12 rad
    # from the last command, a held one with the servo's speed toward the gait.
    assert forward_step(None, [0.5, -0.5], [1.0, 2.0], 6.0, 0.02) == ([0.5, -0.5], [1.0, 2.0])
    pos, vel = forward_step([0.0, 0.0, 0.0], [0.05, 0.5, -0.3], [1.0, 2.0, 0.0], 6.0, 0.02)
    assert pos[0] == 0.05 and vel[0] == 1.0                 # within a tick: as the gait has it
    assert pos[1] == pytest.approx(0.12) and vel[1] == 6.0
    assert pos[2] == pytest.approx(-0.12) and vel[2] == -6.0
    # Caught up over the next ticks, the gait's own values again once within reach.
    previous, target = [0.0], [0.5]
    for _ in range(5):     # 0.12 rad a tick
        previous, _v = forward_step(previous, target, [0.0], 6.0, 0.02)
    assert previous == [0.5]


def test_a_late_tick_is_no_step_on_the_forward_stream(ros):
    # A tick 0.25 s late (this executor blocked, as a starved gait_node on a loaded machine):
    # the gait's pose is far from the last command, and the forward controller would hold
    # that command until the next; what gait_node sends it moves at the servo's speed.
    import rclpy.node
    make_node(ros, omega=3.9, alpha=0.7, servo_max_speed_rad_s=6.0,
              forward_command_topic='forward_position_controller/commands',
              forward_velocity_topic='forward_velocity_controller/commands')
    cmds = ros.listen(JointState, 'joint_commands')
    fwd = ros.listen(Float64MultiArray, 'forward_position_controller/commands')
    assert ros.spin_until(lambda: len(fwd) > 60, 10.0)     # the gait at full amplitude
    blocker = ros.add(rclpy.node.Node('blocker', context=ros.context))
    blocked = []

    def block():
        if not blocked:
            blocked.append(time.monotonic())
            time.sleep(0.25)
    blocker.create_timer(0.01, block)
    n0 = len(cmds)
    assert ros.spin_until(lambda: blocked and len(cmds) > n0 + 20, 10.0)
    steps = [max(abs(a - b) for a, b in zip(m.position, p.position))
             for p, m in zip(cmds[n0 - 1:], cmds[n0:])]
    assert max(steps) > 0.2                 # the gait itself jumped after the late tick
    sent = [max(abs(a - b) for a, b in zip(m.data, p.data)) for p, m in zip(fwd, fwd[1:])]
    assert max(sent) <= 6.0 * 0.02 + 1e-9, max(sent)
    # ... and caught up: the newest forward command is the gait's target of a recent tick
    # again (a tick's joint_commands and forward command reach their listeners apart, and
    # a loaded machine makes more late ticks: within a bound, not at a given moment).
    assert ros.spin_until(
        lambda: tuple(fwd[-1].data) in {tuple(m.position) for m in cmds[-5:]}, 10.0), \
        (list(fwd[-1].data), list(cmds[-1].position))


def test_a_streamed_segment_stops_at_the_joint_limit():
    points = stream_segment([0.5, 1.5, -1.5], [1.0, 2.0, -2.0], 0.02, 1.5708)
    assert points[0] == (0.0, [0.5, 1.5, -1.5], [1.0, 2.0, -2.0])
    t, ahead, ahead_v = points[1]
    assert t == pytest.approx(0.04)
    assert ahead == pytest.approx([0.54, 1.5708, -1.5708])
    assert ahead_v == [1.0, 0.0, 0.0]       # held at the limit, not driven past it
    # Every two ticks on, as far as STREAM_HORIZON_S.
    assert [p[0] for p in points] == pytest.approx([0.04 * k for k in range(len(points))])
    assert points[-1][0] >= STREAM_HORIZON_S > points[-2][0]
    # omega 0: a parabola, p + v t + a t^2 / 2, velocity v + a t.
    for t, pos, vel in stream_segment([0.5], [1.0], 0.02, 1.5708, accelerations=[-10.0]):
        q = 0.5 + t - 0.5 * 10.0 * t**2
        assert pos == pytest.approx([max(q, -1.5708)])
        assert vel == pytest.approx([1.0 - 10.0 * t if q > -1.5708 else 0.0])
    # The gait's wave: a joint at 0.7 sin(omega t + 0.3) followed over the whole second,
    # from its curvature or (none known) from the wave about 0.
    w = 3.9
    p, v, a = 0.7 * math.sin(0.3), 0.7 * w * math.cos(0.3), -0.7 * w * w * math.sin(0.3)
    for accelerations in ([a], None):
        points = stream_segment([p], [v], 0.02, 1.5708, accelerations, 6.0, omega_rad_s=w)
        assert points[-1][0] >= 1.0
        for t, pos, vel in points:
            assert pos == pytest.approx([0.7 * math.sin(w * t + 0.3)])
            assert vel == pytest.approx([0.7 * w * math.cos(w * t + 0.3)])
    # Nothing faster than the servo: a velocity (or a curvature) the slew-limited positions
    # do not follow leaves the segment at the servo's speed.
    points = stream_segment([0.0, 0.0], [9.0, 1.0], 0.02, 1.5708,
                            accelerations=[0.0, 500.0], max_speed_rad_s=6.0)
    assert points[0][2] == [6.0, 1.0]
    assert points[1][1] == pytest.approx([0.24, 0.24])
    assert points[1][2] == pytest.approx([6.0, 6.0])


def test_a_resumed_stream_holds_then_fades_into_the_gait_on_a_fixed_plan():
    fade = resume_fade([0.1, -0.2], 10.0, 1.5708, 6.0)
    assert fade.start_s == pytest.approx(10.2)
    # Long enough that the fade alone moves no joint faster than half the servo speed,
    # wherever the gait's pose is within the limit.
    assert 1.5 * (0.2 + 1.5708) / fade.duration_s <= 3.0 + 1e-9
    gait, gait_v = [1.0, 1.0], [0.5, -0.5]
    assert fade.apply(10.1, gait, gait_v) == ([0.1, -0.2], [0.0, 0.0])
    mid = fade.start_s + fade.duration_s / 2
    pos, _vel = fade.apply(mid, gait, gait_v)
    assert pos == pytest.approx([0.55, 0.4])
    assert fade.apply(fade.start_s + fade.duration_s, gait, gait_v) == (gait, gait_v)
    assert not fade.done(mid) and fade.done(fade.start_s + fade.duration_s)
    # A segment's points follow the same plan, whichever tick builds it.
    for tick_s in (10.0, 10.3, 10.6):
        for t, pos, _vel in stream_segment([1.0], [0.0], 0.02, 1.5708, tick_s=tick_s,
                                           fade=fade._replace(hold=(0.1,))):
            assert pos == pytest.approx([fade.apply(tick_s + t, [1.0], [0.0])[0][0]])


def _stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _sample(points, t_s, before):
    # joint_trajectory_controller's sampling (splines): cubics through the points and their
    # velocities; before the first point from `before` (its state when it took the segment);
    # the last point held past the end.
    def hermite(t0, p0, v0, t1, p1, v1, t):
        h = t1 - t0
        s = (t - t0) / h
        return [a * (2 * s**3 - 3 * s**2 + 1) + u * h * (s**3 - 2 * s**2 + s)
                + b * (-2 * s**3 + 3 * s**2) + w * h * (s**3 - s**2)
                for a, u, b, w in zip(p0, v0, p1, v1)]
    if t_s < points[0][0]:
        return hermite(*before, *points[0], t_s)
    for a, b in zip(points, points[1:]):
        if a[0] <= t_s < b[0]:
            return hermite(*a, *b, t_s)
    return list(points[-1][1])


def _jtc_commands(segments, late_s, hold, update_s=0.01):
    """
    Return [(t s, command)] of a joint_trajectory_controller fed segments, one per update.

    segments: [(stamp s, [(t s, positions, velocities)])], each arriving late_s(tick s) after
    its tick (stamp - update_s); one that ends before it arrives is refused (Jazzy's
    validate_trajectory_msg), the newest taken otherwise; until the first, it holds hold. Each
    update sends the taken segment one update ahead (its command for the next write).
    """
    arrivals = sorted((stamp - update_s + late_s(stamp - update_s), i)
                      for i, (stamp, _pts) in enumerate(segments))
    t = segments[0][0] - 0.05
    end = segments[-1][0] + 0.1
    cmd, vel = list(hold), [0.0] * len(hold)
    taken, out, k = None, [], 0
    while t < end:
        while k < len(arrivals) and arrivals[k][0] <= t:
            stamp, pts = segments[arrivals[k][1]]
            if stamp + pts[-1][0] >= arrivals[k][0]:
                taken = (stamp, [(stamp + tp, p, v) for tp, p, v in pts], (t, cmd, vel))
            k += 1
        if taken is not None:
            nxt = _sample(taken[1], t + update_s, taken[2])
            vel = [(b - a) / update_s for a, b in zip(cmd, nxt)]
            cmd = nxt
        out.append((t, list(cmd)))
        t += update_s
    return out


def test_the_trajectory_stream_never_steps_however_late_its_segments_arrive(ros):
    # Switched back in, and on a loaded machine, the controller's commands move no faster
    # than the servo: each segment taken late (or refused, ending before it arrives), the
    # first one after the resume 150 ms late, a burst of 300 ms of ticks all at once.
    pytest.importorskip('controller_manager_msgs')   # ROS's own Python has it, the venv not
    from controller_manager_msgs.msg import ControllerState
    from controller_manager_msgs.srv import ListControllers
    from snake_common.joints import joint_names
    names = joint_names(9)
    state = {'now': 'inactive'}

    def list_controllers(_request, response):
        response.controller = [ControllerState(name='gait_trajectory_controller',
                                               state=state['now'])]
        return response
    ros.probe.create_service(ListControllers, 'controller_manager/list_controllers',
                             list_controllers)
    make_node(ros, omega=2.0, alpha=0.5, controller_manager='controller_manager',
              trajectory_topic='gait_trajectory_controller/joint_trajectory')
    traj = ros.listen(JointTrajectory, 'gait_trajectory_controller/joint_trajectory', 100)
    cmds = ros.listen(JointState, 'joint_commands', 100)
    joints = ros.publisher(JointState, 'joint_states')
    home = JointState(name=names, position=[0.0] * len(names))

    def spin(seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            joints.publish(home)
            ros.spin_for(0.02)
    spin(2.0)                    # while another controller moves the joints: nothing sent
    assert not traj
    state['now'] = 'active'
    spin(0.1)
    # Through the fade and 2 s of the gait (a loaded machine ticks late: as long as it takes).
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and (
            len(traj) < 2 or _stamp_s(traj[-1]) - _stamp_s(traj[0]) < 3.0):
        spin(0.1)
    segments = [(_stamp_s(m),
                 [(p.time_from_start.sec + p.time_from_start.nanosec * 1e-9,
                   list(p.positions), list(p.velocities)) for p in m.points]) for m in traj]
    assert len(segments) > 30
    first_tick = segments[0][0] - 0.01
    stall = first_tick + 1.6

    def burst(t):
        return stall + 0.3 - t if stall <= t < stall + 0.3 else 0.002
    for late in (lambda t: 0.002, lambda t: 0.15 if t == first_tick else 0.002, burst):
        sent = _jtc_commands(segments, late, [0.0] * len(names))
        speeds = [max(abs(p - q) for p, q in zip(b, a)) / 0.01
                  for (_t, a), (_u, b) in zip(sent, sent[1:])]
        # The launch test's measure (test_ros2_control_launch: a step over the stamps' gap
        # plus 50 ms); where nothing is late, or only the first segment, the servo's own bound
        # (the stream joins the controller's hold on plan, whenever it arrives).
        slack = 0.05 if late is burst else 0.0
        worst = max(s * 0.01 / (0.01 + slack) for s in speeds)
        # If it fails: where (s after the first segment), and the longest gap between the
        # segments' stamps (gait_node's ticks; a segment reaches 1 s ahead).
        at = max(range(len(speeds)), key=speeds.__getitem__)
        gaps = [(round(u - first_tick, 3), round(v - u, 3))
                for (u, _p), (v, _q) in zip(segments, segments[1:])]
        where = (f'at {sent[at][0] - first_tick:.3f} s; the longest gaps between segments '
                 f'(s after the first, gap s): {sorted(gaps, key=lambda g: -g[1])[:3]}')
        assert worst <= 6.0 * 1.05, (worst, 'late' if late is burst else 'on time or first',
                                     where)
        # ... and reach the gait's targets once faded in.
        gait = dict(zip(cmds[-5].name, cmds[-5].position))
        stamp = cmds[-5].header.stamp.sec + cmds[-5].header.stamp.nanosec * 1e-9
        at = min(sent, key=lambda s: abs(s[0] - stamp))[1]
        assert max(abs(a - gait[n]) for a, n in zip(at, names)) < 0.05


def test_an_active_controller_gets_no_stream_until_the_joints_are_known(ros):
    # The controller is active but no joint_states have come (a late joint_state_broadcaster,
    # or DDS that has not matched it yet): the gait's pose streamed now would move the
    # joints from wherever they are in one update. Nothing is streamed until joint_states
    # come; then the stream starts where they say the joints are (held, then faded in).
    pytest.importorskip('controller_manager_msgs')   # ROS's own Python has it, the venv not
    from controller_manager_msgs.msg import ControllerState
    from controller_manager_msgs.srv import ListControllers
    from snake_common.joints import joint_names
    names = joint_names(9)

    def list_controllers(_request, response):
        response.controller = [ControllerState(name='forward_position_controller',
                                               state='active')]
        return response
    ros.probe.create_service(ListControllers, 'controller_manager/list_controllers',
                             list_controllers)
    make_node(ros, omega=2.0, alpha=0.5, controller_manager='controller_manager',
              forward_command_topic='forward_position_controller/commands',
              trajectory_topic='gait_trajectory_controller/joint_trajectory')
    fwd = ros.listen(Float64MultiArray, 'forward_position_controller/commands', 100)
    traj = ros.listen(JointTrajectory, 'gait_trajectory_controller/joint_trajectory', 100)
    cmds = ros.listen(JointState, 'joint_commands', 100)
    # The gait runs and gait_node has heard that its controller is active (5 Hz polls).
    assert ros.spin_until(lambda: len(cmds) > 50, 10.0)
    assert not fwd and not traj
    pose = [0.3 * (-1) ** i for i in range(len(names))]
    joints = ros.publisher(JointState, 'joint_states')
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not (fwd and traj):
        joints.publish(JointState(name=names, position=pose))
        ros.spin_for(0.02)
    assert fwd and traj
    # From where the joints are: the first forward command is the pose, and the segment's
    # points hold it (RESUME_DELAY_S), whatever the gait's pose is by then.
    assert list(fwd[0].data) == pytest.approx(pose)
    assert list(traj[0].points[0].positions) == pytest.approx(pose)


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
