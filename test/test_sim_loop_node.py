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

"""The same inputs through sim_node and through its loop give bit-identical outputs."""

import math
import struct

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from snake_common.joints import joint_names
from snake_sim import sim_node
from snake_sim.physics.loop import CLOCK, Clocks, IMU, SimLoop, STATE
from snake_sim.physics.params import SimNodeSettings, SimParams

pytestmark = [pytest.mark.ros, pytest.mark.sim]
NAMES = joint_names(9)
PERIOD_NS = 20_000_000            # lockstep_period_s 0.02
# A gyro with noise and bias (the same seeded sequence in both), no command timeout (the
# node clock is the wall's in the node, fixed for the loop).
SIM = {'gyro_noise_rad_s': 0.01, 'gyro_bias_rad_s': 0.02, 'imu_latency_s': 0.01}
COMMON = {'real_time': False, 'publish_clock': True, 'camera_enabled': False,
          'command_timeout_s': 0.0, 'command_extrapolation_s': 0.05}


def _bits(values):
    # Bit patterns, so that NaN equals NaN and -0.0 differs from 0.0.
    return [struct.pack('<d', float(v)) for v in values]


def _ns(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


def _make(ros, settings, spin=True):
    overrides = [Parameter(k, value=v) for k, v in {**SIM, **settings, 'scene': 'flat'}.items()]
    node = sim_node.SimNode(context=ros.context, parameter_overrides=overrides)
    if spin:
        ros.add(node)
    loop = SimLoop(SimParams(**SIM), SimNodeSettings(**settings, scene='flat'),
                   Clocks(lambda: 0, lambda: 0))     # a clock that never moves
    # The node built the same configuration from its parameters as the test from the fields.
    assert node.sim_params == loop.params and node._settings == loop.settings
    return node, loop


def _command(k, stamp_ns):
    """Return the k-th joint_commands of the run: stamped, some with velocities, some bad."""
    names = NAMES if k % 3 else NAMES[::2]          # every third one names half the joints
    pos = [0.4 * math.sin(0.35 * k + j) for j in range(len(names))]
    vel = [0.8 * math.cos(0.35 * k + j) for j in range(len(names))] if k % 4 else []
    if k == 9:
        pos[2] = math.nan                            # refused: counted, not followed
    msg = JointState(name=list(names), position=pos, velocity=vel)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    return msg


def _loop_args(msg):
    return (list(msg.name), list(msg.position), list(msg.velocity), msg.header.stamp.sec,
            msg.header.stamp.nanosec)


def _check_states(got, pubs):
    want = [p for p in pubs if p.kind == STATE]
    assert len(got) == len(want) > 10
    for k, (msg, p) in enumerate(zip(got, want)):
        state = p.data
        assert _ns(msg.header.stamp) == p.stamp_ns, k
        assert list(msg.name) == list(state.joint_names)
        assert _bits(msg.position) == _bits(state.joint_positions), k
        assert _bits(msg.velocity) == _bits(state.joint_velocities), k
        assert _bits(msg.effort) == _bits(state.joint_efforts), k
    return want


def _check_imu(got, pubs):
    want = {p.stamp_ns: p.data for p in pubs if p.kind == IMU}
    assert len(want) > 20
    # head/imu is best effort: what arrived (nearly all) is what the loop says.
    assert len(got) >= 0.9 * len(want)
    for msg in got:
        sample = want[_ns(msg.header.stamp)]
        q, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        assert _bits((q.x, q.y, q.z, q.w)) == _bits(sample.orientation)
        assert _bits((w.x, w.y, w.z)) == _bits(sample.angular_velocity)
        assert _bits((a.x, a.y, a.z)) == _bits(sample.linear_acceleration)


def test_sim_node_and_its_loop_agree_in_lockstep(ros):
    # Through DDS: each command opens the next period in both (or, late or refused, none).
    settings = {**COMMON, 'lockstep': True, 'lockstep_period_s': PERIOD_NS * 1e-9}
    node, loop = _make(ros, settings)
    try:
        _lockstep_run(ros, node, loop)
    finally:
        loop.close()


def _lockstep_run(ros, node, loop):
    states = ros.listen(JointState, 'joint_states', 100)
    imu = ros.listen(Imu, 'head/imu', qos_profile_sensor_data)
    clocks = ros.listen(Clock, '/clock', 100)
    pub = ros.publisher(JointState, 'joint_commands')
    # The first period needs no command, only the gait's topics (here the probe's).
    assert ros.spin_until(lambda: clocks, 10.0)
    pubs = []
    out = loop.tick()
    assert out.clock_after_gap
    pubs += out.publications + loop.clock_timer().publications
    for k in range(1, 40):
        clock_ns = loop.lock.clock_ns
        # Mostly stamped at the period's start, some later (ahead of sim time); two late
        # (a past period: the servos follow, time does not move).
        stamp = clock_ns + (7_000_000 if k % 5 == 2 else 0)
        if k in (12, 25):
            stamp = clock_ns - 3 * PERIOD_NS
        msg = _command(k, stamp)
        n = node._received + node._rejected
        pub.publish(msg)
        assert ros.spin_until(lambda: node._received + node._rejected > n, 5.0), k
        out = loop.command(*_loop_args(msg))
        if out.clock_after_gap:
            pubs += out.publications + loop.clock_timer().publications
            assert ros.spin_until(lambda: _ns(clocks[-1].clock) == loop.lock.clock_ns, 5.0)
        else:
            assert not out.publications
    assert (node._lock.periods, node._lock.late) == (loop.lock.periods, loop.lock.late) == (
        37, 2)
    assert node._rejected == loop.rejected == 1
    ros.spin_for(0.3)          # the last messages arrive
    _check_states(states, pubs)
    _check_imu(imu, pubs)
    # /clock: every period's end once (the node republishes it while it waits).
    assert sorted({_ns(c.clock) for c in clocks}) == [p.stamp_ns for p in pubs
                                                      if p.kind == CLOCK]
    # The commands moved the snake.
    assert max(abs(p) for p in states[-1].position) > 0.05


def test_sim_node_and_its_loop_agree_as_fast_as_possible(ros):
    # Not spun: its callbacks are called here with real messages, between its ticks, so
    # that the node and the loop see the commands at the same physics steps.
    node, loop = _make(ros, COMMON, spin=False)
    try:
        states = ros.listen(JointState, 'joint_states', 100)
        imu = ros.listen(Imu, 'head/imu', qos_profile_sensor_data)
        clocks = ros.listen(Clock, '/clock', 100)
        assert ros.spin_until(lambda: node._pub_js.get_subscription_count() > 0
                              and node._pub_clock.get_subscription_count() > 0, 5.0)
        pubs = []
        for k in range(1, 25):
            if k % 2:
                # Stamped in sim time, about where the simulation is (publish_clock).
                msg = _command(k, int(round(node.sim.time_s * 1e9)) - 3_000_000 * (k % 3))
                node._on_command(msg)
                pubs += loop.command(*_loop_args(msg)).publications
            node._tick()
            pubs += loop.tick().publications
            want = sum(p.kind == CLOCK for p in pubs)
            assert ros.spin_until(lambda: len(clocks) >= want, 5.0), k
        assert node.sim.time_s == loop.sim.time_s > 0.7
        assert node._rejected == loop.rejected == 1
        ros.spin_for(0.3)
        _check_states(states, pubs)
        _check_imu(imu, pubs)
        assert [_ns(c.clock) for c in clocks] == [p.stamp_ns for p in pubs if p.kind == CLOCK]
        assert max(abs(p) for p in states[-1].position) > 0.05
    finally:
        node.destroy_node()
        loop.close()
