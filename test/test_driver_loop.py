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

"""driver_node's rules in DriverLoop, without ROS, on a simulated line and a manual clock."""

import dataclasses
import math

import pytest
from snake_driver.boards import SimulatedBoard
from snake_driver.loop import driver_calibration, DriverLoop
from snake_driver.node_settings import DriverSettings
from snake_sim.physics.actuation import SimulatedLine


class Rig:
    """A DriverLoop on a simulated SSC-32 line, the link polled on a manual clock (no thread)."""

    def __init__(self, **overrides):
        self.t = 100.0
        self.settings = DriverSettings(**{'port': 'test', **overrides})
        protocol, cal, path = driver_calibration(self.settings)
        self.board = SimulatedBoard('ssc32', cal, baud=self.settings.baud)
        self.line = SimulatedLine(self.board, lambda: self.t)
        self.loop = DriverLoop(self.settings, protocol, cal, path,
                               serial_factory=lambda **_kw: self.line, clock=lambda: self.t)
        self.line.instant = True
        assert self.loop.link.connect_now()
        self.line.instant = False
        self.loop.mode = 'inactive'      # what start does, without the link's thread

    def run_to(self, t_s):
        link = self.loop.link
        while True:
            wake = max(link.wake_s(), self.t + 1e-6)
            if wake > t_s:
                break
            self.t = wake
            link.poll()
        self.t = t_s

    def command(self, names, positions, now_s, velocities=(), stamp=(0, 0)):
        return self.loop.command(names, positions, velocities, stamp[0], stamp[1], now_s,
                                 self.t)


def texts(lines):
    return [text for _level, text in lines]


def test_inactive_commands_are_ignored_with_a_throttled_warning_after_a_grace():
    rig = Rig()
    assert rig.command(['joint_1_yaw'], [0.3], now_s=0.5) == ()     # within the grace
    first = rig.command(['joint_1_yaw'], [0.3], now_s=1.5)
    assert texts(first) == ['inactive (lifecycle): joint_commands ignored; activate to drive '
                            'the servos']
    rig.t += 4.9
    assert rig.command(['joint_1_yaw'], [0.3], now_s=6.4) == ()     # throttled, 5 s
    rig.t += 0.2
    assert len(rig.command(['joint_1_yaw'], [0.3], now_s=6.6)) == 1
    assert rig.loop.chain.pulses_at(rig.t) == pytest.approx(rig.loop.cal.neutral_pulses())


def test_rejected_commands_hold_the_targets_one_warning_per_2_s():
    rig = Rig()
    rig.loop.activate()
    assert rig.command(['joint_1_yaw'], [0.2], now_s=1.0) == ()
    held = rig.loop.chain.pulses_at(rig.t)
    bad = rig.command(['joint_1_yaw'], [math.nan], now_s=1.1)
    assert len(bad) == 1 and bad[0].level == 'warning'
    assert bad[0].text.startswith('joint_commands ignored, targets held: ')
    rig.t += 1.0
    assert rig.command(['nope'], [0.1], now_s=1.2) == ()         # one throttle for all kinds
    rig.t += 1.0
    assert 'nope' in rig.command(['nope'], [0.1], now_s=1.3)[0].text
    assert rig.loop.chain.pulses_at(rig.t - 2.0) == held
    assert rig.loop.rate.count == 1 and rig.loop.mode == 'active'


def test_a_target_outside_the_pulse_limits_is_said_once_per_joint():
    rig = Rig()
    rig.loop.activate()
    lines = rig.command(['joint_2_yaw'], [5.0], now_s=1.0)
    assert len(lines) == 1 and lines[0].text.startswith('joint_2_yaw = 5.000 rad is outside')
    assert lines[0].text.endswith('rad): clamped')
    assert rig.command(['joint_2_yaw'], [5.0], now_s=1.02) == ()


def test_stamps_map_onto_the_link_clock_and_a_foreign_clock_is_said_once():
    rig = Rig()
    loop = rig.loop
    log = []
    assert loop.link_time_of(10, 250_000_000, 10.5, 100.0, log) == pytest.approx(99.75)
    assert loop.link_time_of(0, 0, 10.5, 100.0, log) == 100.0 and log == []
    assert loop.link_time_of(3, 0, 10.5, 100.0, log) == 100.0
    assert texts(log) == ["joint_commands stamped -7.500 s from this node's clock "
                          '(use_sim_time set on one node but not the other?): taking each '
                          'command as of its arrival (said once)']
    assert loop.link_time_of(30, 0, 10.5, 101.0, log) == 101.0 and len(log) == 1


def test_commands_faster_than_the_frames_are_said_once():
    rig = Rig(frame_rate_hz=20.0)
    rig.loop.activate()
    said = []
    for k in range(60):
        said += rig.command(['joint_1_yaw'], [0.001 * k], now_s=1.0 + 0.004 * k)
    assert len(said) == 1 and 'joint_commands arrive at 250 Hz but the driver sends 20.0 ' \
        'frames/s (frame_rate_hz = 20;' in said[0].text


@pytest.mark.parametrize('on_timeout, mode, action', [
    ('hold', 'timeout_hold', 'holding the last targets'),
    ('neutral', 'timeout_neutral', 'easing to neutral')])
def test_the_watchdog_applies_on_timeout_once(on_timeout, mode, action):
    rig = Rig(on_timeout=on_timeout, command_timeout_s=0.2)
    loop = rig.loop
    loop.activate()
    rig.command(['joint_1_yaw'], [0.3], now_s=1.0)
    rig.run_to(rig.t + 0.5)
    assert not [w for w in loop.tick(1.1).log if w.level == 'warning']
    out = loop.tick(1.25)
    assert texts(w for w in out.log if w.level == 'warning') == [
        f'no joint_commands for 0.2 s: {action}']
    assert loop.mode == mode
    assert loop.tick(1.5).log == ()                                   # once
    level, message, values = loop.diagnostics(1.5)
    assert level == 'warn' and message == 'link up; ' + mode.replace('_', ' ')
    assert dict(values)['command_age_s'] == '0.50'
    neutral = loop.cal.neutral_pulses()
    assert (loop.link.targets() == neutral) == (on_timeout == 'neutral')
    rig.run_to(rig.t + 1.0)
    pos = loop.tick(2.0).positions
    assert pos is not None and len(pos) == len(loop.names)
    assert (abs(pos[0]) < 1e-2) == (on_timeout == 'neutral')


def test_joint_states_are_the_sent_pulses_and_none_while_the_link_is_down():
    rig = Rig(readback=False)
    loop = rig.loop
    loop.activate()
    rig.command(['joint_1_yaw'], [0.25], now_s=1.0, stamp=(1, 0))
    rig.run_to(rig.t + 1.0)
    out = loop.tick(2.0)
    assert out.positions[0] == pytest.approx(0.25, abs=2e-3)
    assert all(p == pytest.approx(0.0, abs=2e-3) for p in out.positions[1:])
    assert dict(loop.diagnostics(2.0)[2])['readback'] == 'off'
    loop.link._state = 'connecting'          # what the link's thread does on a lost port
    assert loop.tick(2.1).positions is None
    assert loop.diagnostics(2.1)[:2] == ('error', 'link down')


def test_deactivate_eases_to_neutral_and_the_lifecycle_shows_in_diagnostics():
    rig = Rig(ease_speed_rad_s=2.0)
    loop = rig.loop
    assert loop.diagnostics(0.0)[:2] == ('ok', 'link up; inactive (lifecycle): holding neutral')
    assert texts(loop.activate()) == ['active: forwarding joint_commands']
    rig.command(['joint_1_yaw'], [0.3], now_s=1.0)
    assert loop.diagnostics(1.0)[:2] == ('ok', 'link up')
    assert texts(loop.deactivate(2.0)) == ['inactive: easing to neutral, joint_commands '
                                           'ignored']
    assert loop.link.targets() == loop.cal.neutral_pulses()
    assert dict(loop.diagnostics(2.0)[2])['lifecycle'] == 'inactive'
    assert rig.command(['joint_1_yaw'], [0.3], now_s=2.5) == ()       # within the grace
    loop.activate()
    rig.command(['joint_3_yaw'], [0.1], now_s=3.0)
    assert loop.mode == 'active' and loop.active


def test_live_settings_reach_the_watchdog_and_the_chain():
    rig = Rig()
    loop = rig.loop
    lead = max(loop.link.lead_s)
    loop.set_settings(dataclasses.replace(rig.settings, command_timeout_s=2.0,
                                          command_extrapolation_s=0.2))
    assert loop.watchdog.timeout_s == 2.0
    assert loop.chain.extrapolation_s == pytest.approx(0.2 + lead)


def test_the_setup_lines_say_what_the_line_carries():
    lines = Rig(baud=9600, frame_rate_hz=100.0).loop.setup_log()
    assert lines[0].level == 'info' and lines[0].text.startswith('ssc32 on test at 9600 baud')
    assert lines[1].level == 'warning' and lines[1].text.startswith(
        'frame_rate_hz = 100 is more than the line carries at 9600 baud: sending at ')
    assert len(Rig().loop.setup_log()) == 1


@pytest.mark.parametrize('on_shutdown', ['neutral', 'release'])
def test_shutdown_eases_to_neutral_and_says_when_it_did_not_get_there(on_shutdown):
    rig = Rig(on_shutdown=on_shutdown, shutdown_timeout_s=0.0)
    loop = rig.loop
    loop.activate()
    rig.command(['joint_1_yaw'], [0.3], now_s=1.0)
    # The link's thread never ran (the rig polls it): nothing was eased.
    lines = loop.shutdown()
    assert texts(w for w in lines if w.level == 'warning') == [
        'shutdown: the servos did not reach neutral in 0 s']
    assert loop.link.targets() == loop.cal.neutral_pulses() and not loop.active


@pytest.mark.parametrize('leave', ['timeout', 'deactivate'])
def test_after_an_ease_to_neutral_a_command_of_some_joints_leaves_the_rest_at_neutral(leave):
    # The servos went to neutral (a silence with on_timeout neutral, or a deactivate): a
    # command that names some joints moves those, and the others stay at neutral, not back
    # to the targets they had before (a jump of the whole body at the servos' speed).
    rig = Rig(on_timeout='neutral', command_timeout_s=0.2)
    loop = rig.loop
    loop.activate()
    rig.command(['joint_1_yaw', 'joint_2_yaw'], [0.3, -0.3], now_s=1.0)
    rig.run_to(rig.t + 0.5)
    if leave == 'timeout':
        loop.tick(1.5)
        assert loop.mode == 'timeout_neutral'
    else:
        loop.deactivate(1.5)
        loop.activate()
    rig.run_to(rig.t + 1.0)
    rig.command(['joint_3_yaw'], [0.1], now_s=2.5)
    rig.run_to(rig.t + 0.5)
    neutral = loop.cal.neutral_pulses()
    sent = loop.link.targets()
    j3 = loop.names.index('joint_3_yaw')
    assert sent[j3] == pytest.approx(loop.cal.joints[j3].pulse_us(0.1), abs=1.0)
    assert [p for i, p in enumerate(sent) if i != j3] == \
        pytest.approx([p for i, p in enumerate(neutral) if i != j3], abs=1.0)
