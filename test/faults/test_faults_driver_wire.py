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
Faults on the serial side, on real ptys: pulses outside the calibration, links that answer garbage.

Every byte the driver writes is decoded independently (wire.py) and every pulse checked
against its channel's calibrated min/max, for all four protocols and from every source:
targets beyond the limits, easing, a bus servo that reads back outside its range at start,
and snake-servo's raw pulse command.
"""

import random
import time

from emulators import make_emulator, PtyPort, wait_for
import pytest
from snake_common.joints import joint_names
from snake_driver.calibration import default_calibration_path, load_calibration
from snake_driver.cli import main as servo_main
from snake_driver.link import LinkConfig, ServoLink
from snake_driver.protocols import make_protocol, PROTOCOLS
import wire

MIN_US, MAX_US = 1000.0, 2000.0     # narrower than the seed robot's, so that clamping bites


def calibration(protocol, tmp_path):
    """Return the seed calibration for protocol, every joint limited to [MIN_US, MAX_US]."""
    import yaml
    name = 'seed_robot_lsc16.yaml' if protocol == 'lsc' else 'seed_robot.yaml'
    with open(default_calibration_path(name)) as f:
        data = yaml.safe_load(f)
    data['defaults'].update(min_us=MIN_US, max_us=MAX_US)
    path = tmp_path / f'cal_{protocol}.yaml'
    path.write_text(yaml.safe_dump(data))
    return load_calibration(path, joint_names(9)), path


def check_wire(protocol, data, cal, period_s):
    """Assert every pulse in data is inside its channel's limits and steps within its speed."""
    return wire.check(protocol, data, cal, period_s)


@pytest.mark.parametrize('protocol', PROTOCOLS)
def test_every_pulse_on_the_wire_is_inside_the_calibration(protocol, tmp_path):
    cal, _path = calibration(protocol, tmp_path)
    # The LX-16A servos read back 540 us at start, below the calibrated minimum.
    emu = make_emulator(protocol, **({'start': 20} if protocol == 'lx16a' else {}))
    port = PtyPort(emu, tmp_path / f'tty_{protocol}')
    baud = 9600 if protocol == 'lsc' else 115200
    link = ServoLink(make_protocol(protocol), cal.channels, cal.neutral_pulses(),
                     cal.max_speeds_us_s(),
                     # The LX-16A's ease ends on its position replies (the settle rule): a
                     # patient reply timeout, as test_driver_link's, so that a loaded machine
                     # (the emulator is a thread of this process) does not turn late replies
                     # into a shutdown that never sees the servos arrive.
                     LinkConfig(port=port.path, baud=baud, reply_timeout_s=0.3,
                                min_backoff_s=0.02, max_backoff_s=0.1),
                     pulse_limits_us=cal.pulse_limits_us())
    try:
        link.start()
        assert wait_for(lambda: link.status().link_up, 3.0), link.status().last_error
        n = len(cal.channels)
        for targets in ([400.0] * n, [2600.0] * n, [float('nan')] * n,
                        [1e308 if i % 2 else -1e308 for i in range(n)],
                        [1500.0 + 300.0 * (-1) ** i for i in range(n)]):
            link.submit(targets)
            time.sleep(0.15)
        # eases to the last targets
        assert link.shutdown(timeout_s=5.0), (link.status(), link.drain_events())
    finally:
        link.stop()
        port.close()
    frames = check_wire(protocol, port.rx_bytes(), cal, link.frame_period_s)
    assert len(frames) >= 5
    warned = [m for _lvl, m in link.drain_events() if 'outside its limits' in m]
    assert warned, 'clamping a target is said (once per channel)'
    if protocol == 'lx16a':
        assert any('reads 540 us' in m for m in warned)


def test_snake_servo_pulse_is_clamped_to_the_calibration_on_the_wire(tmp_path, capsys):
    cal, path = calibration('ssc32', tmp_path)
    port = PtyPort(make_emulator('ssc32'), tmp_path / 'tty_cli')
    try:
        assert servo_main(['--port', port.path, '--calibration', str(path), 'pulse', '3',
                           '99999']) == 0
        assert servo_main(['--port', port.path, '--calibration', str(path), 'move',
                           'joint_2_yaw', '170']) == 0
    finally:
        port.close()
    err = capsys.readouterr().err
    assert 'pulse 99999 us is outside the calibrated range of channel 3' in err
    assert 'joint_2_yaw 170 deg is outside its calibrated range' in err
    pulses = [p for f in wire.decode('ssc32', port.rx_bytes()) for _c, p in f]
    assert pulses and max(pulses) == MAX_US and min(pulses) >= MIN_US


class Garbage:
    """A device that answers every write with random bytes (the wrong baud rate or device)."""

    def __init__(self, seed):
        self.rng = random.Random(seed)

    def feed(self, data, now):
        out = bytes(self.rng.randrange(256) for _ in range(self.rng.randrange(1, 24)))
        return out + b'\r' if self.rng.random() < 0.5 else out   # ends an ASCII reply

    def reset(self):
        pass


@pytest.mark.parametrize('protocol', PROTOCOLS)
def test_a_link_that_answers_garbage_stays_down_with_a_clear_warning(protocol, tmp_path):
    port = PtyPort(Garbage(seed=len(protocol)), tmp_path / f'tty_garbage_{protocol}')
    channels = list(range(1, 17)) if protocol == 'lsc' else list(range(16))
    link = ServoLink(make_protocol(protocol), channels, [1500.0] * 16, [6000.0] * 16,
                     LinkConfig(port=port.path, reply_timeout_s=0.05, min_backoff_s=0.02,
                                max_backoff_s=0.05, query_rate_hz=20.0))
    ups = []
    try:
        link.start()
        deadline = time.monotonic() + 1.5
        while time.monotonic() < deadline:
            ups.append(link.status().link_up)
            time.sleep(0.005)
        status = link.status()
        events = link.drain_events()
    finally:
        link.stop()
        port.close()
    assert not any(ups), 'garbage is not a controller: the link must never be declared up'
    assert status.resets_detected == 0
    assert 'not usable' in status.last_error
    assert any(lvl == 'warn' and 'check the protocol and the baud rate' in m or
               'no reply' in m for lvl, m in events), events
