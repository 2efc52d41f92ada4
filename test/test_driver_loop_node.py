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
The same inputs through driver_node and through its loop give bit-identical outputs.

driver_node runs in-process (a private rclpy Context, real messages) against the SSC-32
emulator on a real pty. What reaches its loop from outside the messages is recorded at the
loop's boundary: the times (node clock, link clock), and the link's answers (its status and
events, whether the shutdown's ease got there), since the link runs on its own thread in
real time. A second DriverLoop, never started, is then driven with the messages the test
sent and those recordings. Compared bit for bit: every joint_states and /diagnostics message
the node published, every line it logged, every pulse the link's frames were computed from
(the chain's pulses_at at the link's times) and every ease to neutral it submitted.
"""

import dataclasses
import gc
import math
import re
import struct
import threading

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from builtin_interfaces.msg import Time  # noqa: E402, I100
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_common.diagnostics import diagnostic_array  # noqa: E402
from snake_common.joints import joint_names  # noqa: E402
from snake_driver.driver_node import DriverNode  # noqa: E402
from snake_driver.loop import driver_calibration, DriverLoop  # noqa: E402
from snake_driver.node_settings import DriverSettings  # noqa: E402

pytestmark = pytest.mark.ros

RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
PARAMS = {'autostart': True, 'command_timeout_s': 0.3, 'on_timeout': 'neutral',
          'frame_rate_hz': 20.0, 'joint_states_rate_hz': 20.0, 'diagnostics_rate_hz': 5.0,
          'query_rate_hz': 20.0, 'reply_timeout_s': 0.05, 'shutdown_timeout_s': 2.0,
          'ease_speed_rad_s': 3.0, 'reconnect.min_backoff_s': 0.02,
          'reconnect.max_backoff_s': 0.1}
LEVELS = {'INFO': 'info', 'WARN': 'warning', 'ERROR': 'error'}


@pytest.fixture(autouse=True)
def _collect_garbage():
    """Free what the nodes leave to the garbage collector here (see test_driver_lifecycle)."""
    yield
    gc.collect()


def _bits(values):
    # Bit patterns, so that NaN equals NaN and -0.0 differs from 0.0.
    return [struct.pack('<d', float(v)) for v in values]


class _Recorder:
    """What crosses a DriverLoop's boundary besides the messages, recorded or replayed."""

    def __init__(self):
        self.calls = []         # (method, time arguments) in the order the node called them
        self.statuses = []      # link.status() answers
        self.events = []        # link.drain_events() answers
        self.shutdowns = []     # (kwargs, link.shutdown() answer)
        self.submits = []       # (pulses, speeds) given to link.submit
        self.pulses = []        # (command count, t, chain.pulses_at(t)) on the link's thread
        self._gen = 0           # chain.command/hold calls begun + ended: odd in one
        self._lock = threading.Lock()

    def record(self, loop):
        """Wrap loop's calls and its link's answers so that they are recorded."""
        link, chain = loop.link, loop.chain
        for name in ('setup_log', 'start', 'activate', 'deactivate', 'command', 'tick',
                     'diagnostics', 'shutdown'):
            self._wrap_call(loop, name)
        for name, into in (('status', self.statuses), ('drain_events', self.events)):
            real = getattr(link, name)
            setattr(link, name, lambda real=real, into=into: into.append(real()) or into[-1])
        real_shutdown, real_submit = link.shutdown, link.submit

        def shutdown(**kwargs):
            self.shutdowns.append((kwargs, real_shutdown(**kwargs)))
            return self.shutdowns[-1][1]

        def submit(pulses, speeds=None):
            self.submits.append((_bits(pulses), _bits(speeds)))
            return real_submit(pulses, speeds)

        link.shutdown, link.submit = shutdown, submit
        real_pulses = chain.pulses_at

        def changes(real):
            # A call that changes the chain (a command, the hold of an ease to neutral).
            def call(*args, **kwargs):
                self._gen += 1
                try:
                    return real(*args, **kwargs)
                finally:
                    self._gen += 1
            return call

        def pulses_at(t):
            before = self._gen
            out = real_pulses(t)
            if before == self._gen and before % 2 == 0:    # no change ran meanwhile
                with self._lock:
                    self.pulses.append((before // 2, np.array(t, dtype=float), _bits(out)))
            return out

        chain.command, chain.hold = changes(chain.command), changes(chain.hold)
        chain.pulses_at = pulses_at

    def _wrap_call(self, loop, name):
        real = getattr(loop, name)

        def call(*args):
            times = args[-2:] if name == 'command' else args
            self.calls.append((name, times))
            return real(*args)

        setattr(loop, name, call)


class _RecordingDriverNode(DriverNode):
    """driver_node with its loop's boundary recorded and what it publishes kept."""

    def __init__(self, **kwargs):
        self.recorder = _Recorder()
        self.published = {'joint_states': [], '/diagnostics': []}
        self.received = 0
        super().__init__(**kwargs)

    def _make_loop(self, settings):
        loop = super()._make_loop(settings)
        self.recorder.record(loop)
        return loop

    def create_publisher(self, msg_type, topic, *args, **kwargs):
        pub = super().create_publisher(msg_type, topic, *args, **kwargs)
        if topic in self.published:
            real, kept = pub.publish, self.published[topic]
            pub.publish = lambda msg: kept.append(msg) or real(msg)
        return pub

    def _on_command(self, msg):
        self.received += 1
        super()._on_command(msg)


def _command(names, positions, velocities=(), stamp=None):
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(p) for p in positions]
    msg.velocity = [float(v) for v in velocities]
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def _replay(settings, rec, sent, port_path):
    """Drive a fresh DriverLoop with the messages sent and rec's recordings; its outputs."""
    protocol, cal, path = driver_calibration(settings)
    loop = DriverLoop(settings, protocol, cal, path)
    link, chain = loop.link, loop.chain
    statuses, events = iter(rec.statuses), iter(rec.events)
    shutdowns = iter(rec.shutdowns)
    link.start = lambda: None                    # never started: the recordings answer
    link.status = lambda: next(statuses)
    link.drain_events = lambda: next(events)
    out = {'log': [], 'states': [], 'diags': [], 'submits': [], 'pulses': [],
           'shutdowns': []}

    def shutdown(**kwargs):
        given, answer = next(shutdowns)
        out['shutdowns'].append((kwargs, answer))
        return answer

    real_submit = link.submit

    def submit(pulses, speeds=None):
        out['submits'].append((_bits(pulses), _bits(speeds)))
        return real_submit(pulses, speeds)

    link.shutdown, link.submit = shutdown, submit
    done = [0]
    pending = list(rec.pulses)

    def evaluate(upto):
        # The pulses the node's link was given with `upto` changes made to the chain.
        while pending and pending[0][0] == upto:
            _k, t, _bits_out = pending.pop(0)
            out['pulses'].append(_bits(chain.pulses_at(t)))

    def changes(real):
        def call(*args, **kwargs):
            evaluate(done[0])
            real(*args, **kwargs)
            done[0] += 1
        return call

    chain.command, chain.hold = changes(chain.command), changes(chain.hold)
    pending.sort(key=lambda p: p[0])          # stable: each count's calls keep their order
    messages = iter(sent)
    for name, times in rec.calls:
        if name == 'command':
            m = next(messages)
            result = loop.command(m.name, m.position, m.velocity, m.header.stamp.sec,
                                  m.header.stamp.nanosec, *times)
        else:
            result = getattr(loop, name)(*times)
        if name == 'tick':
            out['log'].extend(result.log)
            if result.positions is not None:
                out['states'].append(_bits(result.positions))
        elif name == 'diagnostics':
            level, message, values = result
            out['diags'].append(diagnostic_array(
                Time(), 'driver_node', 'servo link', f'{protocol.name}@{port_path}', level,
                message, values).status[0])
        elif result is not None:
            out['log'].extend(result)
    evaluate(done[0])
    assert not pending and next(messages, None) is None
    return out


def _logged(err):
    """Return driver_node's log lines in stderr as (level, text)."""
    lines = []
    for line in err.splitlines():
        m = re.match(r'\[(INFO|WARN|ERROR)\] \[[0-9.]+\] \[driver_node\]: (.*)$', line)
        if m:
            lines.append((LEVELS[m.group(1)], m.group(2)))
    return lines


def test_driver_node_and_its_loop_give_bit_identical_outputs(ros, ssc32, capfd):
    emu, port = ssc32
    params = {**PARAMS, 'port': port.path}
    states = ros.listen(JointState, 'joint_states', RELIABLE)
    node = ros.add(_RecordingDriverNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    pub = ros.publisher(JointState, 'joint_commands', RELIABLE)
    assert ros.wait_for_subscribers(pub)
    rec = node.recorder
    assert ros.spin_until(lambda: rec.statuses and rec.statuses[-1].link_up, 5.0)
    sent = []

    def send(msg, spin_s=0.004):
        sent.append(msg)
        pub.publish(msg)
        assert ros.spin_until(lambda: node.received == len(sent), 2.0)
        ros.spin_for(spin_s)

    def now():
        return node.get_clock().now().to_msg()

    for k in range(30):            # stamped, with velocities, faster than the frames
        send(_command(['joint_1_yaw', 'joint_2_yaw'], [0.01 * k, -0.005 * k], [0.5, -0.25],
                      now()))
    send(_command(['joint_3_yaw'], [5.0], stamp=now()), 0.05)     # out of its limits
    send(_command(['joint_1_yaw'], [math.nan], stamp=now()))      # rejected ...
    send(_command(['no_such_joint'], [0.1], stamp=now()))         # ... throttled
    far = now()
    far.sec += 5
    send(_command(['joint_2_yaw'], [0.2], stamp=far), 0.05)       # another clock: said once
    for k in range(5):                                            # unstamped
        send(_command(['joint_4_yaw'], [0.02 * k]), 0.03)
    ros.spin_for(0.6)                                             # the watchdog: neutral
    send(_command(['joint_1_yaw'], [-0.2], stamp=now()), 0.3)
    node.trigger_deactivate()
    send(_command(['joint_1_yaw'], [0.3], stamp=now()), 1.1)      # in the grace: silent
    for _ in range(3):
        send(_command(['joint_1_yaw'], [0.3], stamp=now()), 0.05)  # one warning, throttled
    node.trigger_activate()
    send(_command(['joint_5_yaw'], [0.15], stamp=now()), 0.3)
    ros.spin_for(0.2)
    ros.remove(node)               # destroy_node: the shutdown's ease to neutral
    err = capfd.readouterr().err

    settings = DriverSettings(**{k.replace('reconnect.', 'reconnect_').replace('.', '_'): v
                                 for k, v in params.items()})
    assert dataclasses.asdict(settings) == dataclasses.asdict(node._settings)
    out = _replay(settings, rec, sent, port.path)

    logged = _logged(err)
    assert logged == [tuple(line) for line in out['log']], err
    texts = '\n'.join(text for _level, text in logged)
    for said in ('bytes a frame', 'active: forwarding', 'sending the newest command each',
                 'joint_3_yaw = 5.000 rad is outside', 'joint_commands ignored, targets held',
                 'stamped +', 'no joint_commands for 0.3 s: easing to neutral',
                 'inactive: easing to neutral', 'inactive (lifecycle): joint_commands ignored'):
        assert said in texts, texts
    assert texts.count('joint_commands ignored, targets held') == 1          # throttled
    assert texts.count('inactive (lifecycle): joint_commands ignored') == 1  # throttled

    published = [_bits(m.position) for m in node.published['joint_states']]
    assert published == out['states'] and len(published) > 20
    assert [_bits(m.position) for m in states] == published[:len(states)]
    assert len(states) >= len(published) - 3
    names = joint_names(settings.n_segments)
    assert all(list(m.name) == names for m in node.published['joint_states'])

    diags = [m.status[0] for m in node.published['/diagnostics']]
    assert len(diags) == len(out['diags']) and len(diags) > 5
    for got, want in zip(diags, out['diags']):
        assert (got.level, got.name, got.message, got.hardware_id) == \
            (want.level, want.name, want.message, want.hardware_id)
        assert [(v.key, v.value) for v in got.values] == [(v.key, v.value) for v in want.values]

    assert out['pulses'] == [bits for _k, _t, bits in sorted(rec.pulses, key=lambda p: p[0])]
    assert len(out['pulses']) > 20
    # One ease to neutral per timeout and deactivate said, and the shutdown's.
    assert out['submits'] == rec.submits
    assert len(rec.submits) == texts.count('easing to neutral') + 1 >= 3
    assert out['shutdowns'] == rec.shutdowns
    if rec.shutdowns[-1][1]:                      # it said the ease got there: it did
        assert emu.position_us(0) == 1500.0
