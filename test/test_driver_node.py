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
driver_node in-process with real rclpy, against an SSC-32 emulator on a pseudo-terminal.

The node is spun by the test's private executor (test/ros_harness.py); the serial I/O runs
on the link's own thread, the emulator on the pty's.
"""

import math
import os
import pathlib
import subprocess
import sys
import time

from emulators import PtyPort, Ssc32Emulator
import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402, I100
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_driver.driver_node import ConfigError, DriverNode  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
US_PER_RAD = 572.958


def make_node(ros, port_path, **overrides):
    params = {'port': str(port_path), 'autostart': True, 'reconnect.min_backoff_s': 0.02,
              'reconnect.max_backoff_s': 0.1, 'reply_timeout_s': 0.05,
              'diagnostics_rate_hz': 10.0, 'shutdown_timeout_s': 2.0, 'query_rate_hz': 20.0}
    params.update(overrides)
    node = DriverNode(context=ros.context,
                      parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    return ros.add(node)


def command(names, positions):
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(p) for p in positions]
    return msg


def diag_values(arr):
    return {kv.key: kv.value for kv in arr.status[0].values}


def test_commands_move_the_servos_and_states_come_back(ros, ssc32):
    emu, port = ssc32
    states = ros.listen(JointState, 'joint_states')
    diags = ros.listen(DiagnosticArray, 'diagnostics')
    make_node(ros, port.path)
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    assert ros.spin_until(lambda: diags and diags[-1].status[0].message == 'link up')
    # A subset of the joints, in another order: mapped by name.
    pub.publish(command(['joint_3_pitch', 'joint_1_yaw'], [0.2, -0.1]))
    assert ros.spin_until(lambda: emu.position_us(10) == round(1500 + US_PER_RAD * 0.2))
    assert emu.position_us(0) == round(1500 - US_PER_RAD * 0.1)
    assert all(emu.position_us(c) == 1500.0 for c in range(16) if c not in (0, 10))

    def state_ok():
        if not states:
            return False
        pos = dict(zip(states[-1].name, states[-1].position))
        return abs(pos['joint_3_pitch'] - 0.2) < 0.02 and abs(pos['joint_1_yaw'] + 0.1) < 0.02
    assert ros.spin_until(state_ok)
    assert len(states[-1].name) == 16 and states[-1].name[0] == 'joint_1_yaw'

    # Bad messages are ignored whole and the targets held.
    for bad in (command(['joint_1_yaw'], [math.nan]),
                command(['joint_1_yaw', 'joint_9_yaw'], [0.3, 0.3]),
                command(['joint_1_yaw', 'joint_2_yaw'], [0.3]),
                command(['joint_1_yaw'], [math.inf])):
        pub.publish(bad)
    ros.spin_for(0.3)
    assert emu.position_us(0) == round(1500 - US_PER_RAD * 0.1)
    # A target beyond the pulse limits is clamped to them.
    pub.publish(command(['joint_2_yaw'], [3.0]))
    assert ros.spin_until(lambda: emu.position_us(1) == 2400.0)

    v = diag_values(diags[-1])
    assert diags[-1].status[0].level == DiagnosticStatus.OK
    assert v['link'] == 'up' and v['protocol'] == 'ssc32' and v['bytes_per_frame'] == '122'
    assert v['firmware'] == 'SSC32-V2.50USB' and v['reconnects'] == '0'
    assert float(v['frame_rate_limit_hz']) == pytest.approx(94.4, abs=0.1)
    assert int(v['frames_sent']) >= 2 and v['command_state'] == 'active'


@pytest.mark.parametrize('on_timeout', ['hold', 'neutral'])
def test_command_timeout(ros, ssc32, on_timeout):
    emu, port = ssc32
    diags = ros.listen(DiagnosticArray, 'diagnostics')
    make_node(ros, port.path, command_timeout_s=0.3, on_timeout=on_timeout,
              ease_speed_rad_s=3.0)
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    assert ros.spin_until(lambda: diags and diags[-1].status[0].message == 'link up')
    pub.publish(command(['joint_1_yaw'], [0.3]))
    held = round(1500 + US_PER_RAD * 0.3)
    assert ros.spin_until(lambda: emu.position_us(0) == held)
    assert ros.spin_until(lambda: diag_values(diags[-1])['command_state'].startswith(
        'timeout'), 3.0)
    if on_timeout == 'neutral':
        assert ros.spin_until(lambda: emu.position_us(0) == 1500.0, 3.0)
        assert diags[-1].status[0].level == DiagnosticStatus.WARN
    else:
        ros.spin_for(0.3)
        assert emu.position_us(0) == held
    # Commands coming back take over again.
    pub.publish(command(['joint_1_yaw'], [-0.2]))
    assert ros.spin_until(lambda: emu.position_us(0) == round(1500 - US_PER_RAD * 0.2))


def test_missing_port_is_reported_then_the_link_comes_up(ros, tmp_path):
    path = tmp_path / 'ttyLATE'
    states = ros.listen(JointState, 'joint_states')
    diags = ros.listen(DiagnosticArray, 'diagnostics')
    make_node(ros, path)
    assert ros.spin_until(lambda: diags and diags[-1].status[0].level ==
                          DiagnosticStatus.ERROR)
    assert diags[-1].status[0].message.startswith('link down: cannot open')
    ros.spin_for(0.2)
    assert not states          # nothing acknowledged while the link is down
    emu = Ssc32Emulator()
    port = PtyPort(emu, path)
    try:
        assert ros.spin_until(lambda: diags[-1].status[0].message == 'link up', 3.0)
        assert ros.spin_until(lambda: bool(states))
        assert emu.position_us(5) == 1500.0       # initialised at neutral
        port.unplug()
        assert ros.spin_until(lambda: diags[-1].status[0].level == DiagnosticStatus.ERROR)
        port.replug()
        assert ros.spin_until(lambda: diag_values(diags[-1])['reconnects'] == '1', 3.0)
        assert diags[-1].status[0].message == 'link up'
    finally:
        port.close()


@pytest.mark.parametrize('on_shutdown, expect', [('neutral', 1500.0), ('release', 0.0)])
def test_shutdown_eases_to_neutral(ros, ssc32, on_shutdown, expect):
    emu, port = ssc32
    node = make_node(ros, port.path, on_shutdown=on_shutdown, ease_speed_rad_s=3.0)
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    pub.publish(command(['joint_4_yaw', 'joint_4_pitch'], [0.4, -0.4]))
    assert ros.spin_until(lambda: emu.position_us(3) == round(1500 + US_PER_RAD * 0.4))
    ros.remove(node)                          # destroy_node: ease, then maybe pulses off
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline and emu.position_us(11) != expect:
        time.sleep(0.005)
    assert emu.position_us(3) == expect and emu.position_us(11) == expect
    if on_shutdown == 'release':
        eased = [m['targets'][3] for m in emu.moves() if m['targets'].get(3)]
        assert eased[-1] == 1500 and len(eased) > 3      # it eased first, then let go


def test_too_fast_commands_are_said_once(ros, ssc32, capfd):
    emu, port = ssc32
    make_node(ros, port.path, frame_rate_hz=20.0)
    pub = ros.publisher(JointState, 'joint_commands')
    assert ros.wait_for_subscribers(pub)
    for k in range(60):
        pub.publish(command(['joint_1_yaw'], [0.001 * k]))
        ros.spin_for(0.004)
    assert ros.spin_until(lambda: emu.position_us(0) == round(1500 + US_PER_RAD * 0.059))
    err = capfd.readouterr().err
    assert err.count('sending the newest command each frame') == 1, err


@pytest.mark.parametrize('overrides, words', [
    ({'protocol': 'dynamixel'}, "protocol = 'dynamixel' is not allowed"),
    ({'on_timeout': 'stop'}, "on_timeout = 'stop' is not allowed"),
    ({'calibration_file': '/nonexistent.yaml'}, "calibration_file = '/nonexistent.yaml'"),
    ({'n_segments': 5}, 'joints.joint_5_yaw is not a known key'),
    ({'frame_rate_hz': 5000.0}, 'frame_rate_hz'),
    ({'protocol': 'maestro', 'calibration_file': str(ROOT / 'config' / 'calibration' /
                                                     'seed_robot.yaml'),
      'maestro.device_number': 200}, 'maestro.device_number'),
])
def test_bad_configuration_is_refused_with_the_key(ros, tmp_path, overrides, words):
    with pytest.raises(ConfigError, match=words.replace('.', r'\.').replace('(', r'\(')):
        DriverNode(context=ros.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in {'port': str(tmp_path / 'x'), 'autostart': True,
                                               **overrides}.items()])


def test_two_joints_on_one_channel_is_refused(ros, tmp_path):
    text = (ROOT / 'config' / 'calibration' / 'seed_robot.yaml').read_text()
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text.replace('joint_2_yaw: {channel: 1}', 'joint_2_yaw: {channel: 0}'))
    with pytest.raises(ConfigError, match='joints.joint_2_yaw.channel = 0 is also the channel '
                                          'of joint_1_yaw'):
        DriverNode(context=ros.context, parameter_overrides=[
            Parameter('port', value=str(tmp_path / 'x')), Parameter('autostart', value=True),
            Parameter('calibration_file', value=str(bad))])


def test_bad_configuration_exits_1_with_one_message(tmp_path):
    env = dict(os.environ)
    env['PYTHONPATH'] = str(ROOT) + os.pathsep + env.get('PYTHONPATH', '')
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, '-m', 'snake_driver.driver_node', '--ros-args', '-p',
         'protocol:=dynamixel', '-p', f'port:={tmp_path / "x"}', '-p', 'autostart:=true'],
        env=env, capture_output=True, text=True, timeout=30)
    assert proc.returncode == 1, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'Traceback' not in proc.stderr, proc.stderr
    assert "bad configuration: protocol = 'dynamixel' is not allowed: it must be one of " \
        "'ssc32', 'maestro', 'lsc', 'lx16a'" in lines[0]
    assert time.monotonic() - t0 < 30


def test_live_parameters_are_checked(ros, ssc32):
    _emu, port = ssc32
    node = make_node(ros, port.path)
    bad = node.set_parameters([Parameter('on_timeout', value='stop')])[0]
    assert not bad.successful and "on_timeout = 'stop' is not allowed" in bad.reason
    assert node.set_parameters([Parameter('on_timeout', value='neutral')])[0].successful
    assert node.get_parameter('on_timeout').value == 'neutral'
    ro = node.set_parameters([Parameter('protocol', value='maestro')])[0]
    assert not ro.successful                  # read-only: needs a restart
    assert node.set_parameters([Parameter('command_timeout_s', value=2.0)])[0].successful
    assert node._core.watchdog.timeout_s == 2.0
    # command_extrapolation_s is live too: the chain follows a command that much past the
    # frames' lead from the next command on (it used to wait for a configure).
    lead = max(node._link.lead_s)
    assert node._core.chain.extrapolation_s == pytest.approx(0.05 + lead)
    assert node.set_parameters([Parameter('command_extrapolation_s', value=0.2)])[0].successful
    assert node._core.chain.extrapolation_s == pytest.approx(0.2 + lead)


def test_the_driver_reports_its_command_path_for_the_gait(ros, ssc32):
    # Latched on actuation/timing: a gait started later still learns that an SSC-32 frame
    # at 115200 baud acts 41 ms after it is sent, 50 frames/s (snake_driver.link).
    _emu, port = ssc32
    make_node(ros, port.path, servo_class='hs422')
    ros.spin_for(0.3)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = ros.listen(Float64MultiArray, 'actuation/timing', latched)
    assert ros.spin_until(lambda: got, 3.0)
    lead, period = got[-1].data
    assert lead == pytest.approx(0.0406, abs=0.001) and period == pytest.approx(0.02)
