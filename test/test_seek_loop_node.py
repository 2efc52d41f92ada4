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

"""The same inputs through seek_node and through its loop give bit-identical outputs."""

import dataclasses
import math
import struct

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from snake_seek.behaviour import SeekParams
from snake_seek.detector import angles_to_ray
from snake_seek.loop import GAIT_NAMES, SeekLoop
from snake_seek.node_settings import SeekNodeSettings
from snake_seek.seek_node import SeekNode
from std_msgs.msg import String
from std_srvs.srv import SetBool

pytestmark = pytest.mark.ros

T0_NS = 100 * 10**9
PERIOD_NS = 50_000_000            # rate_hz 20, seek_node's default
SETTINGS = {'rate_hz': 20.0, 'target_timeout_s': 0.5}
SEEK = {'hold_s': 0.2, 'near_hold_s': 0.1, 'lost_timeout_s': 0.4, 'bearing_window_s': 0.3}
TICKS = 110
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


class _CountingSeekNode(SeekNode):
    """seek_node counting its ticks and what it received, so the test knows each arrived."""

    def __init__(self, **kwargs):
        self.ticks = self.targets = self.commands = 0
        super().__init__(**kwargs)

    def _tick(self):
        self.ticks += 1
        super()._tick()

    def _on_target(self, msg):
        self.targets += 1
        super()._on_target(msg)

    def _on_gait_command(self, msg):
        self.commands += 1     # its own too: they come back to its subscription
        super()._on_gait_command(msg)


def _bits(values):
    # Bit patterns, so that NaN equals NaN and -0.0 differs from 0.0.
    return [struct.pack('<d', float(v)) for v in values]


def _point(k, now_ns):
    """Return the target point sent before tick k at clock now_ns: (xyz, stamp ns), or None."""
    if 4 <= k < 22 or 40 <= k < 70 or 86 <= k < 90:
        bearing = math.radians(25.0 * math.sin(0.4 * k))
        distance = 2.5 - 0.03 * k if k < 70 else 1.2
        if 60 <= k < 70:
            distance = 0.35 - 0.02 * (k - 60)     # through stop_distance_m: arrived
        xyz = tuple(float(v) for v in angles_to_ray(bearing, 0.0) * distance)
        stamp_ns = now_ns - 20_000_000
        if k in (7, 8, 30 + 18):
            xyz = (math.nan, 0.0, 2.0)             # not finite: one warning per 2 s
        if k == 9:
            xyz = (0.0, 0.0, 0.0)                  # zero: the same throttle
        if k in (10, 11):
            stamp_ns = now_ns - 3 * 10**9          # 3 s old: stale
        if k == 12:
            stamp_ns = now_ns + 2 * 10**9          # 2 s in the future: stale too
        if k == 13:
            stamp_ns = 0                           # unstamped: new on arrival
        return xyz, stamp_ns
    return None


# Before tick k: ('enable', bool) through the service, ('pad', values) a gait/command from
# another node, ('param', name, value) a live parameter change.
EVENTS = {
    2: [('enable', True)],
    3: [('enable', True)],                          # already enabled
    16: [('param', 'turn_gain', 0.6)],
    75: [('enable', False)],                        # one stop at the next tick
    78: [('enable', True)],
    84: [('pad', (1.0, 0.5, -0.2))],                # the pad wins: disabled, no stop
    88: [('enable', True), ('param', 'yield_to_others', False)],
    92: [('pad', (0.5, 0.5, 0.1))],                 # not yielding: ignored
    95: [('enable', False), ('enable', True)],      # enabled again before the tick: no stop
    100: [('enable', False)],
}


def test_seek_node_and_its_loop_give_bit_identical_outputs(ros, capfd):
    overrides = [Parameter(k, value=v) for k, v in {**SETTINGS, **SEEK}.items()]
    node = ros.add(_CountingSeekNode(context=ros.context, parameter_overrides=overrides
                                     + [Parameter('use_sim_time', value=True)]))
    settings = SeekNodeSettings(**SETTINGS)
    loop = SeekLoop(SeekParams(**SEEK), settings, node.resolve_service_name('seek/enable'))
    expected_states = []
    lines = []

    def take(out):
        lines.extend(out.log)
        if out.state is not None:
            expected_states.append(out.state)
        return out

    take(loop.start(0.0))
    commands = ros.listen(JointState, 'gait/command', RELIABLE)
    states = ros.listen(String, 'seek/state', QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    target = ros.publisher(PointStamped, 'target', RELIABLE)
    pad = ros.publisher(JointState, 'gait/command', RELIABLE)
    clock = ros.publisher(Clock, '/clock')
    client = ros.probe.create_client(SetBool, 'seek/enable')
    for pub, count in ((target, 1), (pad, 2), (clock, 1)):
        assert ros.wait_for_subscribers(pub, count=count)
    assert ros.spin_until(lambda: node._pub_cmd.get_subscription_count() >= 2)
    assert ros.spin_until(client.service_is_ready, 5.0)
    assert ros.spin_until(lambda: node.get_clock().now().nanoseconds == 0 and states, 2.0)
    own = 0           # own commands published (each comes back to its subscription once)
    pads = 0
    replies = []
    now_ns = 0
    for k in range(TICKS):
        t_ns = T0_NS + k * PERIOD_NS
        now_s = now_ns * 1e-9
        for event in EVENTS.get(k, []):
            if event[0] == 'enable':
                future = client.call_async(SetBool.Request(data=event[1]))
                assert ros.spin_until(future.done, 5.0)
                replies.append(future.result().message)
                settings = dataclasses.replace(settings, enabled=event[1])
                take(loop.set_settings(settings, now_s))
            elif event[0] == 'param':
                _, name, value = event
                assert node.set_parameters([Parameter(name, value=value)])[0].successful
                if name in {f.name for f in dataclasses.fields(SeekParams)}:
                    loop.set_params(loop.params.replace(**{name: value}))
                else:
                    settings = dataclasses.replace(settings, **{name: value})
                    take(loop.set_settings(settings, now_s))
            else:
                msg = JointState(name=list(GAIT_NAMES), position=list(event[1]))
                msg.header.stamp = Time(sec=now_ns // 10**9, nanosec=now_ns % 10**9)
                pads += 1
                n, m = node.commands, len(commands)
                pad.publish(msg)
                assert ros.spin_until(lambda: node.commands > n and len(commands) > m, 5.0)
                take(loop.other_command(now_s))
                if not loop.enabled and settings.enabled:
                    # The node's parameter follows (applying it changes nothing more).
                    settings = dataclasses.replace(settings, enabled=False)
                    take(loop.set_settings(settings, now_s))
        point = _point(k, now_ns)
        if point is not None:
            xyz, stamp_ns = point
            msg = PointStamped()
            msg.header.stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
            msg.point.x, msg.point.y, msg.point.z = xyz
            n = node.targets
            target.publish(msg)
            assert ros.spin_until(lambda: node.targets > n, 5.0), f'target before tick {k}'
            take(loop.target(*xyz, stamp_ns // 10**9, stamp_ns % 10**9, now_s))
        # One clock step, one tick.
        n, ticks = len(commands), node.ticks
        clock.publish(Clock(clock=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)))
        assert ros.spin_until(lambda: node.ticks > ticks, 3.0), f'tick {k}'
        assert node.ticks == ticks + 1, 'one clock step, one tick'
        now_ns = t_ns
        cmd = take(loop.tick(t_ns * 1e-9)).command
        if cmd is None:
            ros.spin_for(0.02)
            assert len(commands) == n, f'tick {k}: the node published, the loop did not'
            continue
        own += 1
        # Its own command heard by the rig and come back to the node itself.
        assert ros.spin_until(lambda: len(commands) > n and node.commands >= own + pads, 3.0)
        assert len(commands) == n + 1, f'tick {k}'
        got = commands[-1]
        assert got.header.stamp.sec * 10**9 + got.header.stamp.nanosec == t_ns
        assert list(got.name) == list(GAIT_NAMES)
        assert _bits(got.position) == _bits([cmd.omega, cmd.alpha, cmd.gamma]), f'tick {k}'
    assert ros.spin_until(lambda: len(states) >= len(expected_states), 3.0)
    assert [s.data for s in states] == expected_states
    # The run went through what the rules are for.
    assert {'idle', 'search', 'approach', 'lost', 'arrived'} <= set(expected_states)
    assert replies == ['seek enabled', 'seek enabled (it already was)', 'seek disabled',
                       'seek enabled', 'seek enabled', 'seek disabled', 'seek enabled',
                       'seek disabled']
    assert node.get_parameter('enabled').value is False and not loop.enabled
    # What the loop says the node logs, in that order.
    err = capfd.readouterr().err
    logged = [line.split(']: ', 1)[1] for line in err.splitlines()
              if '[seek_node]' in line and ('[WARN]' in line or '[INFO]' in line)]
    assert logged[1:] == [text for _, text in lines]        # [0]: the start-up line
    texts = [text for _, text in lines]
    assert sum('not finite' in t for t in texts) == 2      # k 7 and 8 throttled, 48 not
    assert sum('s old' in t for t in texts) == 1
    assert sum('the other node drives' in t for t in texts) == 1
