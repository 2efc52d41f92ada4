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

"""The same inputs through gait_node and through its loop give bit-identical outputs."""

import math
import struct

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Twist
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from snake_gait.gait_node import GaitNode, STATE_NAMES
from snake_gait.loop import GaitLoop
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.params import GaitParams

T0_NS = 100 * 10**9
PERIOD_NS = 20_000_000            # rate_hz 50
SETTINGS = {'rate_hz': 50.0, 'command_timeout_s': 0.3, 'imu_latency_s': 0.015}
GAIT = {'head_correction': 'feedback', 'omega': 0.0, 'alpha': 0.3}


class _CountingGaitNode(GaitNode):
    """gait_node counting what it received, so that the test knows each input arrived."""

    def __init__(self, **kwargs):
        self.received = 0
        super().__init__(**kwargs)

    def _on_gait_command(self, msg):
        self.received += 1
        super()._on_gait_command(msg)

    def _on_cmd_vel(self, msg):
        self.received += 1
        super()._on_cmd_vel(msg)

    def _on_imu(self, msg):
        self.received += 1
        super()._on_imu(msg)


def _bits(values):
    # Bit patterns, so that NaN equals NaN and -0.0 differs from 0.0.
    return [struct.pack('<d', float(v)) for v in values]


def _inputs(k, t_ns):
    """Return the messages sent at clock t_ns, before tick k: (kind, message, loop args)."""
    out = []
    if k % 7 == 1 and k < 30:
        msg = JointState(name=['omega', 'alpha', 'gamma'],
                         position=[0.4 + 0.1 * k, 0.25 + 0.01 * k, 0.02 * math.sin(k)])
        out.append(('gait/command', msg, (list(msg.name), list(msg.position))))
    if k == 12:
        msg = JointState(name=['omega', 'speed'], position=[math.nan, 1.0])   # refused
        out.append(('gait/command', msg, (list(msg.name), list(msg.position))))
    if k in (20, 21):
        tw = Twist()
        tw.linear.x, tw.angular.z = 0.15, -0.4 + 0.1 * k
        out.append(('cmd_vel', tw, (tw.linear.x, tw.angular.z)))
    for j in range(2):            # two samples a tick, like a 100 Hz IMU
        imu = Imu()
        stamp_ns = t_ns - (j + 1) * 7_000_000
        if k % 11 == 5:
            stamp_ns = t_ns + 50_000_000            # in the future: not trusted
        imu.header.stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        yaw = 0.01 * k + 0.003 * j
        quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = quat
        if k % 5 == 3:
            imu.orientation_covariance[0] = -1.0     # gyro only
            quat = None
        imu.angular_velocity.z = 0.05 * math.cos(0.3 * k + j)
        if k == 9 and j == 1:
            imu.angular_velocity.z = math.inf        # refused
        out.append(('head/imu', imu, (imu.header.stamp.sec, imu.header.stamp.nanosec, quat,
                                      imu.angular_velocity.z)))
    return out


def test_gait_node_and_its_loop_give_bit_identical_outputs(ros, capfd):
    overrides = [Parameter(k, value=v) for k, v in {**SETTINGS, **GAIT}.items()]
    node = ros.add(_CountingGaitNode(context=ros.context, parameter_overrides=overrides
                                     + [Parameter('use_sim_time', value=True)]))
    loop = GaitLoop(GaitParams(**GAIT), GaitNodeSettings(**SETTINGS))
    commands = ros.listen(JointState, 'joint_commands')
    states = ros.listen(JointState, 'gait/state')
    pubs = {'gait/command': ros.publisher(JointState, 'gait/command'),
            'cmd_vel': ros.publisher(Twist, 'cmd_vel'),
            'head/imu': ros.publisher(Imu, 'head/imu', qos_profile_sensor_data),
            '/clock': ros.publisher(Clock, '/clock')}
    for pub in pubs.values():
        assert ros.wait_for_subscribers(pub)
    assert ros.spin_until(lambda: len(commands) == 0 and node.get_clock().now().nanoseconds
                          == 0, 2.0)
    stopped = []
    lines = []
    for k in range(60):
        t_ns = T0_NS + k * PERIOD_NS
        if k:
            for kind, msg, args in _inputs(k, t_ns - PERIOD_NS):
                n = node.received
                for _ in range(3):      # head/imu is best effort: send again if it got lost
                    pubs[kind].publish(msg)
                    if ros.spin_until(lambda: node.received > n, 2.0):
                        break
                assert node.received == n + 1, f'{kind} at tick {k} did not arrive'
                now_s = (t_ns - PERIOD_NS) * 1e-9
                lines += getattr(loop, {'gait/command': 'gait_command', 'cmd_vel': 'cmd_vel',
                                        'head/imu': 'imu'}[kind])(*args, now_s)
        n = len(commands)
        pubs['/clock'].publish(Clock(clock=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)))
        assert ros.spin_until(lambda: len(commands) > n and len(states) > n, 3.0)
        assert len(commands) == n + 1, 'one clock step, one tick'
        got, state = commands[-1], states[-1]
        assert got.header.stamp.sec * 10**9 + got.header.stamp.nanosec == t_ns
        tick = loop.tick(t_ns)
        out = tick.output
        stopped.append(tick.watchdog_stopped)
        lines += tick.log
        assert list(got.name) == list(out.names)
        assert _bits(got.position) == _bits(out.positions), f'tick {k}'
        assert _bits(got.velocity) == _bits(out.velocities), f'tick {k}'
        assert list(state.name) == list(STATE_NAMES)
        assert _bits(state.position) == _bits(
            [out.omega, out.alpha, out.gamma, out.phase, out.correction, out.correction_g,
             out.correction_h, out.caterpillar_weight]), f'tick {k}'
    # The run went through what the rules are for: moving, a watchdog stop, IMU samples used.
    assert sum(stopped) == 1
    assert max(abs(p) for p in commands[35].position) > 0.1
    assert loop.gen.targets['omega'] == node._loop.gen.targets['omega'] == 0.0
    # What the loop says the node logs, in that order, and the inputs refused were said.
    err = capfd.readouterr().err
    logged = [line.split(']: ', 1)[1] for line in err.splitlines()
              if '[gait_node]' in line and ('[WARN]' in line or '[INFO]' in line)]
    assert logged[1:] == [text for _, text in lines]        # [0]: the start-up line
    assert any('angular_velocity.z = inf' in text for _, text in lines)
    assert any('nan' in text for _, text in lines)
