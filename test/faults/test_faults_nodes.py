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
One fault test per class and per node: gait_node, sim_node, driver_node and teleop_node.

Real rclpy, each test with a private Context (test/ros_harness.py); messages go through a
real publisher and the node's own subscription; the driver talks to an emulator on a pty.
Each node's CallbackGuard must have caught nothing: the inputs are handled at the root.
"""

import math

from emulators import make_emulator, PtyPort
import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from geometry_msgs.msg import Twist  # noqa: E402, I100
from node_probe import all_finite, counting, Feeder, Watch  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState, Joy  # noqa: E402
from snake_common.joints import joint_names  # noqa: E402
from snake_driver.driver_node import ConfigError, DriverNode  # noqa: E402
from snake_gait.gait_node import GaitNode  # noqa: E402
from snake_gait.params import GaitParams  # noqa: E402
from snake_gait.teleop_node import TeleopNode  # noqa: E402
from snake_sim.sim_node import SimNode  # noqa: E402
from test_faults_driver_wire import calibration  # noqa: E402
import wire  # noqa: E402

pytestmark = [pytest.mark.ros]
NAMES = joint_names(9)
BIG = 1.7976931348623157e308
# 10^4 names, one repeated: the quadratic duplicate check took 1.75 s over these.
HUGE_NAMES = [f'joint_{k}_yaw' for k in range(1, 10 ** 4)] + ['joint_1_yaw']
HUGE_KNOWN = NAMES * 625        # every name a joint's, each repeated


def params(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def js(names, positions, velocities=()):
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(p) for p in positions]
    msg.velocity = [float(v) for v in velocities]
    return msg


def stamp_dt_s(prev, msg):
    """Return the time between two stamps, s, exact (float s since 1970 lose 0.2 us)."""
    def ns(m):
        return m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
    return (ns(msg) - ns(prev)) * 1e-9


def check_gait_outputs(msgs, p=GaitParams()):
    """Every joint target finite, within the joint limit, and each step within the servo."""
    assert len(msgs) > 2
    for prev, msg in zip(msgs, msgs[1:]):
        assert all_finite(msg.position) and all_finite(msg.velocity)
        assert max(abs(x) for x in msg.position) <= p.joint_limit_rad + 1e-9
        dt = stamp_dt_s(prev, msg)
        step = max(abs(a - b) for a, b in zip(msg.position, prev.position))
        assert step <= p.servo_max_speed_rad_s * dt + 1e-9, (step, dt)


# ------------------------------------------------------------------------- gait_node

def make_gait(ros, **kw):
    cls = counting(GaitNode, '_on_gait_command', '_on_cmd_vel', '_on_imu')
    return ros.add(cls(context=ros.context, parameter_overrides=params(omega=3.0, **kw)))


def test_gait_node_survives_a_cmd_vel_that_overflows_the_gain(ros):
    node = make_gait(ros)
    out = Watch(ros, JointState, 'joint_commands')
    feed = Feeder(ros, node, Twist, 'cmd_vel', '_on_cmd_vel')
    for x in (BIG, -BIG, 1e300, 5e-324):
        msg = Twist()
        msg.linear.x = x
        msg.angular.z = -x
        assert feed.send(msg, settle_s=0.05)
    n = len(out.msgs)
    assert ros.spin_until(lambda: len(out.msgs) > n + 5, 2.0), 'gait_node stopped publishing'
    assert node._guard.failures == {}
    check_gait_outputs(out.msgs)


def test_gait_node_rejects_a_huge_gait_command_by_its_size_without_stalling(ros):
    node = make_gait(ros)
    out = Watch(ros, JointState, 'joint_commands')
    feed = Feeder(ros, node, JointState, 'gait/command', '_on_gait_command')
    assert ros.spin_until(lambda: len(out.msgs) > 3, 3.0)
    start = len(out.msgs)
    assert feed.send(js(HUGE_NAMES, [0.0] * len(HUGE_NAMES)), settle_s=0.2)
    assert node.longest_s['_on_gait_command'] < 0.5      # was 1.75 s
    assert out.longest_gap_s(start) < 0.75
    assert node._loop.gen.targets['omega'] == 3.0              # nothing applied
    assert node._guard.failures == {}


def test_a_callback_that_raises_is_caught_logged_and_the_node_keeps_publishing(ros):
    node = make_gait(ros)
    out = Watch(ros, JointState, 'joint_commands')
    assert ros.spin_until(lambda: len(out.msgs) > 2, 3.0)
    real_step = node._loop.gen.step
    calls = []

    def step_that_fails_once(*args):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError('injected fault')
        return real_step(*args)
    node._loop.gen.step = step_that_fails_once
    n = len(out.msgs)
    assert ros.spin_until(lambda: len(out.msgs) > n + 5, 3.0), 'the node died with its tick'
    assert node._guard.failures == {'tick': 1}
    check_gait_outputs(out.msgs[n:])


def test_gait_node_takes_head_correction_off_as_the_yaml_bool(ros):
    node = make_gait(ros, head_correction=False)          # `-p head_correction:=off`
    assert node.get_parameter('head_correction').value == 'off'
    assert node.set_parameters([Parameter('head_correction', value='kinematic')])[0].successful
    assert node.set_parameters([Parameter('head_correction', value=False)])[0].successful
    assert node.get_parameter('head_correction').value == 'off'
    assert node._params.head_correction == 'off'
    refused = node.set_parameters([Parameter('head_correction', value=True)])[0]
    assert not refused.successful and 'off, fixed, kinematic' in refused.reason


# ------------------------------------------------------------------------- sim_node

def make_sim(ros):
    cls = counting(SimNode, '_on_command')
    return ros.add(cls(context=ros.context, parameter_overrides=params(
        real_time=False, scene='flat', camera_enabled=False, publish_clock=True)))


def test_sim_node_survives_commands_whose_extrapolation_overflows(ros):
    node = make_sim(ros)
    out = Watch(ros, JointState, 'joint_states')
    feed = Feeder(ros, node, JointState, 'joint_commands', '_on_command')
    for pos, vel in ((1.0, BIG), (BIG, BIG), (-BIG, -1e300), (0.5, 5e-324)):
        assert feed.send(js(NAMES, [pos] * len(NAMES), [vel] * len(NAMES)), settle_s=0.1)
        targets = node.sim.joint_targets
        assert all_finite(targets) and max(abs(targets)) <= node.sim_params.joint_limit_rad
    n = len(out.msgs)
    assert ros.spin_until(lambda: len(out.msgs) > n + 5, 3.0), 'sim_node stopped publishing'
    assert node._guard.failures == {} and node._rejected == 0
    assert all(all_finite(m.position) for m in out.msgs)


def test_sim_node_rejects_a_huge_command_by_its_size_without_stalling(ros):
    node = make_sim(ros)
    feed = Feeder(ros, node, JointState, 'joint_commands', '_on_command')
    assert feed.send(js(HUGE_NAMES, [0.0] * len(HUGE_NAMES)))
    assert feed.send(js(HUGE_KNOWN, [0.0] * len(HUGE_KNOWN)))
    assert node._rejected == 2 and node.longest_s['_on_command'] < 0.5   # was 1.75 s
    assert node._guard.failures == {}


# ------------------------------------------------------------------------- driver_node

def make_driver(ros, port, **kw):
    base = {'port': port, 'autostart': True, 'reconnect__min_backoff_s': 0.02,
            'reply_timeout_s': 0.05,
            'diagnostics_rate_hz': 10.0, 'shutdown_timeout_s': 2.0, 'query_rate_hz': 20.0}
    base.update(kw)
    over = [Parameter(k.replace('__', '.'), value=v) for k, v in base.items()]
    return ros.add(counting(DriverNode, '_on_command')(context=ros.context,
                                                       parameter_overrides=over))


def test_driver_node_refuses_a_quoted_number_in_the_calibration_naming_the_key(ros, tmp_path):
    path = tmp_path / 'quoted.yaml'
    lines = ['defaults:', '  servo_max_speed_rad_s: "6.0"', 'joints:']
    lines += [f'  {n}: {{channel: {i}}}' for i, n in enumerate(NAMES)]
    path.write_text('\n'.join(lines) + '\n')
    with pytest.raises(ConfigError, match=r"defaults.servo_max_speed_rad_s = '6.0' is not "
                                          'allowed: it must be a number'):
        DriverNode(context=ros.context, parameter_overrides=params(
            port=str(tmp_path / 'none'), calibration_file=str(path), autostart=True))


def test_driver_node_keeps_lx16a_pulses_inside_the_calibration_from_a_readback_outside(
        ros, tmp_path):
    cal, path = calibration('lx16a', tmp_path)
    port = PtyPort(make_emulator('lx16a', start=20), tmp_path / 'tty_lx')   # reads 540 us
    try:
        node = make_driver(ros, port.path, protocol='lx16a', calibration_file=str(path))
        states = Watch(ros, JointState, 'joint_states')
        feed = Feeder(ros, node, JointState, 'joint_commands', '_on_command')
        assert ros.spin_until(lambda: states.msgs, 3.0), 'the link never came up'
        for pos in (BIG, -BIG, 0.3, -3.0, 0.0):
            assert feed.send(js(NAMES, [pos] * len(NAMES), [BIG] * len(NAMES)), settle_s=0.1)
        ros.spin_for(0.3)
        assert node._guard.failures == {}
        lo, hi = cal.joints[0].angle_limits_rad()
        for m in states.msgs:
            assert all_finite(m.position)
        # joint_states reports where the servos are: outside the limits until the first
        # frame has moved them in (a read-back in that window tells the truth); after it,
        # inside them for good.
        first_in = next(k for k, m in enumerate(states.msgs)
                        if all(lo - 1e-3 <= x <= hi + 1e-3 for x in m.position))
        assert all(lo - 1e-3 <= x <= hi + 1e-3
                   for m in states.msgs[first_in:] for x in m.position)
        assert len(states.msgs) - first_in >= 5
        ros.remove(node)                                   # eases to neutral
        period = 1.0 / 50.0
        frames = wire.check('lx16a', port.rx_bytes(), cal, period)
        assert len(frames) > 16
    finally:
        port.close()


# ------------------------------------------------------------------------- teleop_node

def test_teleop_node_survives_joy_extremes_and_floods(ros):
    cls = counting(TeleopNode, '_on_joy')
    node = ros.add(cls(context=ros.context, parameter_overrides=params(
        require_enable_button=False)))
    out = Watch(ros, JointState, 'gait/command')
    feed = Feeder(ros, node, Joy, 'joy', '_on_joy')
    for axes, buttons in (([3.4e38, -3.4e38, 1e-45, -1.0], [2 ** 31 - 1, -2 ** 31]),
                          ([math.nan] * 10 ** 4, [1] * 10 ** 4), ([], []),
                          ([0.0, 1.0, 0.0, -1.0], [0, 0, 0, 0, 1])):
        msg = Joy()
        msg.axes = axes
        msg.buttons = buttons
        assert feed.send(msg, settle_s=0.1)
    assert node._guard.failures == {} and node.longest_s['_on_joy'] < 0.5
    assert out.msgs and all(all_finite(m.position) for m in out.msgs)
    for m in out.msgs:
        v = dict(zip(m.name, m.position))
        assert abs(v['omega']) <= 3.927 + 1e-9 and 0.0 <= v['alpha'] <= 1.0472 + 1e-9
        assert abs(v['gamma']) <= 0.3 + 1e-9
