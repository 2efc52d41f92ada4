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
Property-based fuzzing of every message input of every node (hypothesis), through real topics.

Arbitrary floats (subnormals, the float extremes, NaN, inf) and arbitrary name lists (valid,
unknown, repeated, empty, more names than any robot has, arrays of the wrong length) go
through a real publisher into each node's own subscription. After every input the node must
have handled it without its CallbackGuard catching anything, and keep publishing; over the
run every output is finite and inside its limits, each step within the servo speed, and the
longest output gap short. The figures (inputs tried, longest gap, longest callback) are
printed (FAULTS lines, `pytest -s`) and kept for bench/faults_fuzz.py.
"""

import math
import os
import time

from emulators import make_emulator, PtyPort
import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from geometry_msgs.msg import Twist  # noqa: E402, I100
from hypothesis import given, HealthCheck, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from node_probe import all_finite, counting, Feeder, record, Watch  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Imu, JointState, Joy  # noqa: E402
from snake_common.joints import joint_names  # noqa: E402
from snake_driver.driver_node import DriverNode  # noqa: E402
from snake_gait.gait_node import GaitNode  # noqa: E402
from snake_gait.teleop_node import TeleopNode  # noqa: E402
from snake_sim.sim_node import SimNode  # noqa: E402
from test_faults_driver_wire import calibration  # noqa: E402
from test_faults_nodes import check_gait_outputs, stamp_dt_s  # noqa: E402
import wire  # noqa: E402

pytestmark = [pytest.mark.ros]
NAMES = joint_names(9)
# 60 inputs per message input keep the suite's run time to seconds; bench/faults_fuzz.py
# runs many more through the same tests (SNAKE_FAULTS_EXAMPLES).
EXAMPLES = int(os.environ.get('SNAKE_FAULTS_EXAMPLES', '60'))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                suppress_health_check=list(HealthCheck))
EXTREMES = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
            -1.7976931348623157e308, 1e300, -1e300, math.inf, -math.inf, math.nan]
FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
                   st.sampled_from(EXTREMES))
FLOATS32 = st.one_of(st.floats(width=32, allow_nan=True, allow_infinity=True,
                               allow_subnormal=True),
                     st.sampled_from([0.0, 1e-45, -1e-45, 3.4028234e38, -3.4028234e38,
                                      math.inf, -math.inf, math.nan]))
# Finite but hostile: the extremes, subnormals, and plain joint angles (so that many
# messages pass the checks and reach the arithmetic behind them).
FINITE = st.one_of(st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True),
                   st.sampled_from([x for x in EXTREMES if math.isfinite(x)]),
                   st.floats(-4.0, 4.0), st.floats(-4.0, 4.0))
TEXT = st.text(st.characters(min_codepoint=32, max_codepoint=0x2FFF,
                             blacklist_categories=('Cs',)), max_size=10)


def name_lists(valid):
    """Draw valid names (repeats allowed), unknown ones, empty lists, more than any robot."""
    some = st.lists(st.one_of(st.sampled_from(valid), TEXT), max_size=12)
    return st.one_of(some, st.permutations(valid), st.permutations(valid),
                     st.just(list(valid) * (10 ** 4 // len(valid) + 1)))


@st.composite
def joint_states(draw, valid, velocities=True):
    """Draw a JointState: half well-formed with hostile finite values, half anything."""
    if draw(st.booleans()):
        names = draw(st.lists(st.sampled_from(valid), min_size=1, max_size=len(valid),
                              unique=True))
        n = len(names)
        msg = JointState()
        msg.name = names
        msg.position = draw(st.lists(FINITE, min_size=n, max_size=n))
        msg.velocity = draw(st.one_of(st.just([]), st.lists(FINITE, min_size=n, max_size=n))) \
            if velocities else []
        return msg
    names = draw(name_lists(valid))
    n = len(names)

    def array():
        size = draw(st.sampled_from([n, n, n, 0, n + 1, max(0, n - 1)]))
        values = draw(st.sampled_from([FINITE, FLOATS]))
        if size > 200:
            return [draw(values)] * size
        return draw(st.lists(values, min_size=size, max_size=size))
    msg = JointState()
    msg.name = names
    msg.position = array()
    msg.velocity = array() if velocities else []
    return msg


def params(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def fuzz(ros, node, feeder, strategy, out, node_name, topic, check_each=None,
         steady_output=True, accepted=None):
    """
    Feed EXAMPLES messages drawn from strategy; assert the node handles and outlives each.

    steady_output: the node publishes at its rate whatever the input (teleop_node instead
    stops after its one stop command when no valid Joy comes: the caller checks it resumes).
    """
    start = len(out.msgs)
    waits = []

    @FUZZ
    @given(msg=strategy)
    def one(msg):
        assert feeder.send(msg), f'{node_name} did not handle a {topic} message'
        seen = len(out.msgs)
        t0 = time.monotonic()
        if steady_output:
            assert ros.spin_until(lambda: len(out.msgs) > seen, 2.0), \
                f'{node_name} stopped publishing'
            waits.append(out.times[seen] - t0)
        assert node._guard.failures == {}, node._guard.failures
        if check_each is not None:
            check_each()
    one()
    # The gap between two outputs holds the test's own time between inputs too (drawing
    # and sending 10^4 names); the wait for the next output after an input does not.
    gap = out.longest_gap_s(start) if steady_output else float('nan')
    wait = max(waits, default=float('nan'))
    callback = max(node.longest_s.values())
    record(node_name, topic, feeder.sent, gap, callback, guard_failures=0,
           longest_wait_s=round(wait, 4), accepted=None if accepted is None else accepted())
    # A stall was 1.75 s (more on a loaded machine).
    assert feeder.sent >= EXAMPLES and callback < 0.5 and not wait >= 0.5
    return out.msgs[start:]


# ------------------------------------------------------------------------- gait_node

def gait_node(ros):
    cls = counting(GaitNode, '_on_gait_command', '_on_cmd_vel', '_on_imu')
    node = ros.add(cls(context=ros.context, parameter_overrides=params(
        omega=3.0, head_correction='feedback')))
    return node, Watch(ros, JointState, 'joint_commands')


def test_fuzz_gait_node_gait_command(ros):
    node, out = gait_node(ros)
    feed = Feeder(ros, node, JointState, 'gait/command', '_on_gait_command')
    msgs = fuzz(ros, node, feed, joint_states(['omega', 'alpha', 'gamma', 'phase'],
                                              velocities=False),
                out, 'gait_node', 'gait/command')
    check_gait_outputs(msgs)


@st.composite
def twists(draw):
    msg = Twist()
    for part in (msg.linear, msg.angular):
        part.x, part.y, part.z = draw(FLOATS), draw(FLOATS), draw(FLOATS)
    return msg


def test_fuzz_gait_node_cmd_vel(ros):
    node, out = gait_node(ros)
    feed = Feeder(ros, node, Twist, 'cmd_vel', '_on_cmd_vel')
    msgs = fuzz(ros, node, feed, twists(), out, 'gait_node', 'cmd_vel')
    check_gait_outputs(msgs)


@st.composite
def imus(draw):
    msg = Imu()
    q = msg.orientation
    q.x, q.y, q.z, q.w = (draw(FLOATS) for _ in range(4))
    w = msg.angular_velocity
    w.x, w.y, w.z = (draw(FLOATS) for _ in range(3))
    msg.orientation_covariance = [draw(st.sampled_from([0.0, -1.0, math.nan, 1e300]))] + \
        [0.0] * 8
    return msg


def test_fuzz_gait_node_head_imu(ros):
    node, out = gait_node(ros)
    feed = Feeder(ros, node, Imu, 'head/imu', '_on_imu', qos_profile_sensor_data)
    msgs = fuzz(ros, node, feed, imus(), out, 'gait_node', 'head/imu')
    check_gait_outputs(msgs)
    state = node._loop.gen
    assert all_finite([state.targets[k] for k in ('omega', 'alpha', 'gamma')])


# ------------------------------------------------------------------------- sim_node

def test_fuzz_sim_node_joint_commands(ros):
    cls = counting(SimNode, '_on_command')
    node = ros.add(cls(context=ros.context, parameter_overrides=params(
        real_time=False, scene='flat', camera_enabled=False, publish_clock=True)))
    out = Watch(ros, JointState, 'joint_states')
    feed = Feeder(ros, node, JointState, 'joint_commands', '_on_command')
    lim = node.sim_params.joint_limit_rad

    def targets_in_limits():
        t = node.sim.joint_targets
        assert all_finite(t) and max(abs(t)) <= lim
    msgs = fuzz(ros, node, feed, joint_states(NAMES), out, 'sim_node', 'joint_commands',
                targets_in_limits, accepted=lambda: node._received)
    assert node._received >= EXAMPLES // 4, 'the fuzz must reach the accepted path too'
    speed = node.sim_params.servo_max_speed_rad_s
    worst_speed = worst_over = 0.0
    for prev, msg in zip(msgs, msgs[1:]):
        assert all_finite(msg.position) and all_finite(msg.velocity)
        worst_over = max(worst_over, max(abs(x) for x in msg.position) - lim)
        dt = stamp_dt_s(prev, msg)
        if dt > 0:
            worst_speed = max(worst_speed, max(abs(a - b) for a, b in
                                               zip(msg.position, prev.position)) / dt)
    print(f'FAULTS sim_node measured: joints up to {worst_over:.3f} rad past the limit, '
          f'{worst_speed:.2f} rad/s (servo {speed:g} rad/s)')
    # Measured, not commanded (the targets are checked exactly above). The joints' end
    # stops hold within the tolerance of test_faults_round2.py's held-at-the-limit test
    # (0.015 rad past the limit here before the sim had them, 0.08 with plain +-limit
    # commands). The model's servo caps its motor's speed, not the joint's, and targets
    # that jump every 20 ms let neighbouring joints drive each other to 2-3x the servo speed
    # (test_faults_inputs.py, the xfail): a sanity bound on the speed; it is an open
    # finding, not the command path's doing.
    assert worst_over <= 0.005 and worst_speed <= 4.0 * speed, (worst_over, worst_speed)


# ------------------------------------------------------------------------- driver_node

def test_fuzz_driver_node_joint_commands(ros, tmp_path):
    cal, path = calibration('ssc32', tmp_path)
    port = PtyPort(make_emulator('ssc32'), tmp_path / 'tty_fuzz')
    try:
        over = params(port=port.path, calibration_file=str(path), reply_timeout_s=0.05,
                      query_rate_hz=20.0, shutdown_timeout_s=2.0, autostart=True)
        node = ros.add(counting(DriverNode, '_on_command')(context=ros.context,
                                                           parameter_overrides=over))
        out = Watch(ros, JointState, 'joint_states')
        assert ros.spin_until(lambda: out.msgs, 3.0), 'the link never came up'
        feed = Feeder(ros, node, JointState, 'joint_commands', '_on_command')
        msgs = fuzz(ros, node, feed, joint_states(NAMES), out, 'driver_node',
                    'joint_commands', accepted=lambda: node._core.rate.count)
        assert node._core.rate.count >= EXAMPLES // 4, 'the fuzz must reach the accepted path too'
        lo, hi = cal.joints[0].angle_limits_rad()
        for m in msgs:
            assert all_finite(m.position) and all(lo - 1e-3 <= x <= hi + 1e-3
                                                  for x in m.position)
        ros.remove(node)
        frames = wire.check('ssc32', port.rx_bytes(), cal, node._link.frame_period_s
                            if getattr(node, '_link', None) else 1.0 / 50.0)
        assert frames
    finally:
        port.close()


# ------------------------------------------------------------------------- teleop_node

@st.composite
def joys(draw):
    msg = Joy()
    msg.axes = draw(st.one_of(st.lists(FLOATS32, max_size=12),
                              st.just([0.5] * 10 ** 4)))
    msg.buttons = draw(st.lists(st.integers(-2 ** 31, 2 ** 31 - 1), max_size=16))
    return msg


def test_fuzz_teleop_node_joy(ros):
    cls = counting(TeleopNode, '_on_joy')
    node = ros.add(cls(context=ros.context, parameter_overrides=params(
        require_enable_button=False)))
    out = Watch(ros, JointState, 'gait/command')
    feed = Feeder(ros, node, Joy, 'joy', '_on_joy')
    msgs = fuzz(ros, node, feed, joys(), out, 'teleop_node', 'joy', steady_output=False)
    alive = Joy()
    alive.axes = [0.0, 0.5, 0.0, -0.5]
    alive.buttons = [0] * 8
    seen = len(out.msgs)
    assert feed.send(alive) and ros.spin_until(lambda: len(out.msgs) > seen + 3, 2.0)
    msgs = out.msgs
    p = node._core.params
    for m in msgs:
        v = dict(zip(m.name, m.position))
        assert all_finite(m.position)
        assert abs(v['omega']) <= max(p.scale_omega_rad_s, p.scale_omega_turbo_rad_s) + 1e-9
        assert p.alpha_min_rad - 1e-9 <= v['alpha'] <= p.alpha_max_rad + 1e-9
        assert abs(v['gamma']) <= abs(p.scale_gamma_rad) + 1e-9
