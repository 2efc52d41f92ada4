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
The actuation chain on all four protocols: the frames for known stamped commands.

The driver's link and chain run on a manual clock against the board models (line time at
the baud rate, the board's interpolation and pulse period): the board's output follows a
stamped ramp with no lag at any frame phase, stays inside the calibration, and the
simulation's command path writes the very bytes the driver's does. Commands sent ahead by
the path's lead (as gait_node sends them once the driver reports it) reach the board at the
learned correction's harmonics; the servo class's backlash inverse puts the servo model's
output where it was asked to be.
"""

import math
import pathlib
import sys

import numpy as np
import pytest
from snake_common.joints import joint_names
from snake_driver.actuation import actuation_timing, ActuationChain, PLAY_SPEED_RAD_S
from snake_driver.actuation import servo_chain
from snake_driver.boards import PULSE_PERIOD_S, SimulatedBoard
from snake_driver.calibration import default_calibration_path, load_calibration
from snake_driver.link import LinkConfig
from snake_driver.node_settings import DEFAULT_CALIBRATIONS, DriverSettings
from snake_driver.protocols import make_protocol
from snake_driver.servos import profile
from snake_sim.physics.actuation import BoardActuation, SimulatedLine
from snake_sim.physics.servo_model import ServoBank

sys.path.insert(0, str(pathlib.Path(__file__).parent / 'faults'))
import wire  # noqa: E402

BAUDS = {'ssc32': 115200, 'maestro': 115200, 'lsc': 9600, 'lx16a': 115200}
NAMES = joint_names(9)


def calibration(protocol):
    return load_calibration(default_calibration_path(DEFAULT_CALIBRATIONS[protocol]), NAMES)


class Rig:
    """The driver's link and chain (servo_chain, driver_node's defaults) on a manual clock."""

    def __init__(self, protocol, phase_s=0.0, servo=None):
        self.t = phase_s
        self.cal = calibration(protocol)
        self.board = SimulatedBoard(protocol, self.cal, baud=BAUDS[protocol])
        self.line = SimulatedLine(self.board, lambda: self.t)
        self.written = []
        write = self.line.write
        self.line.write = lambda data: self.written.append((self.t, bytes(data))) or write(data)
        d = DriverSettings()
        config = LinkConfig(port='test', baud=BAUDS[protocol], frame_rate_hz=d.frame_rate_hz,
                            readback=d.readback, query_rate_hz=d.query_rate_hz)
        self.link, self.chain = servo_chain(make_protocol(protocol), self.cal, config,
                                            d.command_extrapolation_s,
                                            serial_factory=lambda **_kw: self.line,
                                            clock=lambda: self.t, servo=servo)
        self.line.instant = True
        assert self.link.connect_now()
        self.line.instant = False
        self.link.follow(self.chain.pulses_at)

    def run_to(self, t_s):
        while True:
            wake = max(self.link.wake_s(), self.t + 1e-6)
            if wake > t_s:
                break
            self.t = wake
            self.link.poll()
        self.t = t_s


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lsc', 'lx16a'])
def test_the_link_sleeps_while_a_reply_is_awaited(protocol):
    # wake_s() is how long the link's thread sleeps (ServoLink._sleep). With a reply awaited
    # and a query queued behind it, or a frame a half-duplex bus holds back, it once said
    # "now": the LX-16A link's thread spun through every reply, 160,000 polls a second,
    # a core and the GIL taken from driver_node (and from the simulation, in process).
    rig = Rig(protocol)
    polls = []
    poll = rig.link.poll
    rig.link.poll = lambda: polls.append(rig.t) or poll()
    for k in range(1, 101):                     # 2 s of commands at 50 Hz
        rig.run_to(0.02 * k)
        rig.chain.command(0.02 * k, np.full(16, 0.1 * math.sin(k / 10.0)), np.zeros(16))
    status = rig.link.status()
    assert status.link_up and status.missed_replies == 0
    assert status.frames_sent >= 0.8 * 2.0 * min(50.0, status.frame_rate_limit_hz)
    # Frames (50/s) and queries (10 rounds/s, a query per servo on a bus), a few wakes each.
    assert len(polls) < 2.0 * 1500, f'{len(polls)} polls in 2 s'
    if rig.link.protocol.knows_position:
        assert status.readback_age_s < 0.2                # the replies still come in


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lsc', 'lx16a'])
@pytest.mark.parametrize('phase_s', [0.0, 0.0071, 0.0133])
def test_the_board_output_follows_a_stamped_ramp_without_lag(protocol, phase_s):
    # Every joint on a ramp of 0.5 rad/s from -0.3 rad, commanded at 50 Hz with stamps and
    # velocities, as gait_node sends them. Were frames computed for when they are sent
    # (not for when they act), the output would lag by 33 ms (SSC-32) to 124 ms (LSC at
    # 9600 baud): 17-62 mrad here.
    rig = Rig(protocol, phase_s)
    v = 0.5
    errs = []
    for k in range(1, 150):
        t_cmd = 0.02 * k
        rig.run_to(t_cmd)
        rig.chain.command(t_cmd, np.full(16, -0.3 + v * t_cmd), np.full(16, v))
        if t_cmd > 1.0:
            for dt in np.arange(0.0, 0.02, 0.001):
                t = t_cmd + dt
                rig.run_to(t)
                got = np.asarray(rig.board.joint_targets(t))
                errs.append(got - (-0.3 + v * t))
    errs = np.asarray(errs)
    period = PULSE_PERIOD_S[protocol] or 0.0
    quantum = 2.0 * make_protocol(protocol).resolution_us / rig.cal.joints[0].us_per_rad
    # A servo sees a new width once a pulse (it holds it for a period): within half a
    # period either side, centred on the ramp. A board without move times (the Maestro)
    # holds each target for a frame too, and its pulses start where its own clock says: at
    # one frame phase the two holds add up, at another they overlap (a bias of up to half
    # a period, either way).
    bias = 0.003 if make_protocol(protocol).has_move_time else 0.5 * period
    assert abs(errs.mean()) < v * bias + quantum
    assert np.abs(errs).max() <= v * (0.5 * period + bias + 0.004) + quantum


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lsc', 'lx16a'])
def test_frames_stay_inside_the_calibration_and_on_the_grid(protocol):
    rig = Rig(protocol)
    for k in range(1, 200):
        rig.run_to(0.02 * k)
        side = 1.0 if (k // 50) % 2 else -1.0
        rig.chain.command(0.02 * k, np.full(16, side * 3.0), np.full(16, side * 50.0))
    frames = wire.decode(protocol, b''.join(d for _t, d in rig.written))
    assert len(frames) > 20
    proto = make_protocol(protocol)
    limits = dict(zip(rig.cal.channels, rig.cal.pulse_limits_us()))
    at_limit = 0
    for frame in frames:
        for ch, pw in frame:
            lo, hi = limits[ch]
            assert lo <= pw <= hi
            assert pw == proto.quantize_us(pw)
            at_limit += pw in (proto.quantize_us(lo), proto.quantize_us(hi))
    assert at_limit > 0


@pytest.mark.parametrize('protocol, servo, ahead', [('ssc32', None, False),
                                                    ('lx16a', None, False),
                                                    ('ssc32', 'hs422', True),
                                                    ('lsc', 'hs422', True)])
def test_the_simulation_writes_the_bytes_the_driver_writes(protocol, servo, ahead):
    # sim_node's and the pipeline's command path (BoardActuation with driver_node's
    # defaults) and the driver's (servo_chain as driver_node builds it), same commands;
    # with a servo class (its backlash inverse) and commands sent ahead by the lead too.
    prof = None if servo is None else profile(servo)
    rig = Rig(protocol, servo=prof)
    sim = BoardActuation(protocol, rig.cal, baud=BAUDS[protocol], servo=prof)
    assert sim.timing == actuation_timing(rig.link)
    lead = sim.timing.lead_s + 0.02 if ahead else 0.0
    sent = []
    write = sim.line.write
    sim.line.write = lambda data: sent.append((sim._t, bytes(data))) or write(data)
    for k in range(1, 80):
        t = 0.02 * k
        pos = np.full(16, 0.4 * math.sin(2.0 * (t + lead)))
        vel = np.full(16, 0.8 * math.cos(2.0 * (t + lead)))
        rig.run_to(t)
        rig.chain.command(t + lead, pos, vel)
        sim.command(t + lead, pos, vel, now_s=t)
    rig.run_to(1.7)
    sim.advance(1.7)
    assert len(rig.written) > 1.5 / rig.link.frame_period_s
    assert [d for _t, d in sent] == [d for _t, d in rig.written]
    assert [t for t, _d in sent] == pytest.approx([t for t, _d in rig.written], abs=1e-5)


def test_the_chain_holds_a_command_past_its_window():
    chain = ActuationChain(2, 0.05)
    chain.command(1.0, [0.1, -0.2], [1.0, 2.0])
    pos, vel = chain.targets(1.02)
    assert pos == pytest.approx([0.12, -0.16])
    pos, vel = chain.targets(5.0)            # the commander is gone: no run-away
    assert pos == pytest.approx([0.15, -0.1]) and list(vel) == [0.0, 0.0]
    chain.command(1.02, [0.12], [1.2], index=[0])
    per_joint = chain.targets(np.array([1.04, 1.04]))[0]
    assert per_joint[0] == pytest.approx(0.12 + 1.2 * 0.02)


def _board_gain(protocol, freq_hz, ahead):
    # The complex gain from the commanded waveform to the board's output at freq_hz, every
    # joint on 0.05 rad at freq_hz, commanded at 50 Hz with stamps and velocities: for the
    # tick (ahead False) or the path's lead plus a tick ahead (as gait_node does once the
    # driver reports its timing).
    rig = Rig(protocol)
    w = 2.0 * math.pi * freq_hz
    lead = rig.link.lead_s[0] + 0.02 if ahead else 0.0
    got = []
    for k in range(1, 200):
        t_tick = 0.02 * k
        rig.run_to(t_tick)
        t = t_tick + lead
        rig.chain.command(t, np.full(16, 0.05 * math.sin(w * t)),
                          np.full(16, 0.05 * w * math.cos(w * t)))
        if t_tick > 1.0:
            for dt in np.arange(0.0, 0.02, 0.002):
                rig.run_to(t_tick + dt)
                got.append((t_tick + dt, rig.board.joint_targets(t_tick + dt)[0]))
    t, y = np.asarray(got).T
    return complex(2.0 * np.mean(y * np.exp(-1j * w * t))) / (-0.05j)


@pytest.mark.parametrize('protocol, freq_hz', [('ssc32', 5.0), ('maestro', 5.0),
                                               ('lsc', 3.0), ('lx16a', 5.0)])
def test_commands_sent_ahead_reach_the_board_at_the_learned_harmonics(protocol, freq_hz):
    # The feedback correction's higher harmonics (5 Hz: the eighth of the thesis gait; 3 Hz
    # on the LSC's 17 frames/s) through the frames. Sent ahead and interpolated they arrive
    # as commanded, less what the board's own interpolation and pulses take; extrapolated
    # by velocity and curvature over the lead, a long lead inflates them (1.4x on an SSC-32
    # at 115200 baud, 3.4x on an LSC board at 9600 and 3.7x with 145 deg of phase at 5 Hz),
    # where the learning goes unstable.
    ahead = _board_gain(protocol, freq_hz, True)
    assert 0.85 < abs(ahead) < 1.05
    assert abs(math.degrees(np.angle(ahead))) < 15.0
    if protocol in ('ssc32', 'lsc'):
        assert abs(_board_gain(protocol, freq_hz, False)) > 1.3


def test_the_servo_class_sets_the_backlash_inverse_and_the_path_reports_its_timing():
    cal = calibration('ssc32')
    config = LinkConfig(port='test', baud=115200)
    link, chain = servo_chain(make_protocol('ssc32'), cal, config, 0.05,
                              servo=profile('hs422'))
    # Half the HS-422's 1 deg play plus half its 8 us (0.8 deg) deadband.
    assert chain.play_rad == pytest.approx(np.full(16, math.radians(0.9)))
    assert actuation_timing(link) == (pytest.approx(max(link.lead_s)), pytest.approx(0.02))
    _link, plain = servo_chain(make_protocol('ssc32'), cal, config, 0.05)
    assert not plain.play_rad.any()
    # Moving up the pulse is the angle's plus the offset, moving down less it, still none.
    for v, sign in ((1.0, 1.0), (-1.0, -1.0), (0.0, 0.0)):
        chain.command(0.0, np.full(16, 0.2), np.full(16, v))
        plain.command(0.0, np.full(16, 0.2), np.full(16, v))
        offset = np.subtract(chain.pulses_at(0.0), plain.pulses_at(0.0))
        assert offset == pytest.approx(np.full(16, sign * math.radians(0.9) * 572.958),
                                       abs=1e-3)
    chain.command(0.0, np.full(16, 0.2), np.full(16, 0.5 * PLAY_SPEED_RAD_S))
    half = np.subtract(chain.pulses_at(0.0), plain.pulses_at(0.0))
    assert half == pytest.approx(np.full(16, 0.5 * math.radians(0.9) * 572.958), abs=1e-3)


def test_the_simulated_board_compensates_only_the_class_it_is_told():
    # As driver_node: no servo_class, no compensation (the simulated servos' own profile
    # does not switch it on); actuation_servo_class names the class, as servo_class does.
    from snake_sim.physics.actuation import make_actuation
    assert not make_actuation('ssc32', NAMES, 0.05).chain.play_rad.any()
    act = make_actuation('ssc32', NAMES, 0.05, servo_class='hs422')
    assert act.chain.play_rad == pytest.approx(np.full(16, math.radians(0.9)))
    assert act.timing.frame_period_s == pytest.approx(0.02)


@pytest.mark.parametrize('name', ['hs422', 'lx16a', 'hs5645mg'])
def test_the_backlash_inverse_brings_the_servo_model_to_its_turning_points(name):
    # One servo of the class (snake_sim.physics.servo_model, its joint following its
    # output) on the thesis gait's 0.625 Hz, 20 deg: without the inverse each turning point
    # falls short by half the play plus half the deadband (the motor stops that short of
    # the target, then crosses the play before the joint turns); with it, within 0.15 deg.
    prof = profile(name)
    amp, w, dt = math.radians(20.0), 2.0 * math.pi * 0.625, 1e-3
    short = {}
    for comp in (False, True):
        chain = ActuationChain(1, 0.05, [lambda a: a], curvature=True,
                               play_rad=0.0 if not comp else
                               0.5 * (prof.backlash_rad + prof.deadband_rad))
        bank = ServoBank(prof, 1)
        bank.reset([0.0])
        out, vel, peaks = 0.0, 0.0, []
        for i in range(int(4.0 / dt)):
            t = i * dt
            if i % 20 == 0:
                chain.command(t, [amp * math.sin(w * t)], [amp * w * math.cos(w * t)])
            pos, v, _f = bank.command(chain.pulses_at(t), [out], [vel], dt)
            out, vel = float(pos[0]), float(v[0])
            if t > 1.6:
                peaks.append(out)
        short[comp] = math.degrees(amp - max(peaks)), math.degrees(amp + min(peaks))
    expected = math.degrees(0.5 * (prof.backlash_rad + prof.deadband_rad))
    for s in short[False]:
        assert s == pytest.approx(expected, abs=0.2)
    for s in short[True]:
        assert abs(s) < 0.15


def test_the_in_process_board_takes_a_pulse_phase_and_its_targets_follow_it():
    # The pipeline's board (run_episode's actuation_pulse_phase_s): its pulses start at the
    # phase given, and the targets averaged over a physics step change at those edges.
    from snake_sim.physics.actuation import make_actuation
    act = make_actuation('ssc32', NAMES, 0.05, pulse_phase_s=0.007, step_s=0.001)
    assert act.board.board.pulse_phase_s == 0.007
    act.command(0.0, np.full(len(NAMES), 0.3))
    act.targets(0.5)                      # the link has moved the joints there by now
    act.command(0.5, np.zeros(len(NAMES)))
    got = {round(t, 3): act.targets(t)[0][0] for t in np.arange(0.5, 0.62, 0.001)}
    change = [t for t in sorted(got)[1:] if abs(got[t] - got[round(t - 0.001, 3)]) > 1e-6]
    # Every change of the target lies on a pulse edge, 7 ms past a multiple of 20 ms (the
    # step just before an edge takes part of it).
    assert change and all(round((t + 0.001 - 0.007) % 0.02, 3) in (0.0, 0.001, 0.02)
                          or round((t - 0.007) % 0.02, 3) in (0.0, 0.02) for t in change), change
