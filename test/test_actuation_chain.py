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
simulation's command path writes the very bytes the driver's does.
"""

import math
import pathlib
import sys

import numpy as np
import pytest
from snake_common.joints import joint_names
from snake_driver.actuation import ActuationChain, servo_chain
from snake_driver.boards import PULSE_PERIOD_S, SimulatedBoard
from snake_driver.calibration import default_calibration_path, load_calibration
from snake_driver.link import LinkConfig
from snake_driver.node_settings import DEFAULT_CALIBRATIONS, DriverSettings
from snake_driver.protocols import make_protocol
from snake_sim.physics.actuation import BoardActuation, SimulatedLine

sys.path.insert(0, str(pathlib.Path(__file__).parent / 'faults'))
import wire  # noqa: E402

BAUDS = {'ssc32': 115200, 'maestro': 115200, 'lsc': 9600, 'lx16a': 115200}
NAMES = joint_names(9)


def calibration(protocol):
    return load_calibration(default_calibration_path(DEFAULT_CALIBRATIONS[protocol]), NAMES)


class Rig:
    """The driver's link and chain (servo_chain, driver_node's defaults) on a manual clock."""

    def __init__(self, protocol, phase_s=0.0):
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
                                            clock=lambda: self.t)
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


@pytest.mark.parametrize('protocol', ['ssc32', 'lx16a'])
def test_the_simulation_writes_the_bytes_the_driver_writes(protocol):
    # sim_node's and the pipeline's command path (BoardActuation with driver_node's
    # defaults) and the driver's (servo_chain as driver_node builds it), same commands.
    rig = Rig(protocol)
    sim = BoardActuation(protocol, rig.cal, baud=BAUDS[protocol])
    sent = []
    write = sim.line.write
    sim.line.write = lambda data: sent.append((sim._t, bytes(data))) or write(data)
    for k in range(1, 80):
        t = 0.02 * k
        pos = np.full(16, 0.4 * math.sin(2.0 * t))
        vel = np.full(16, 0.8 * math.cos(2.0 * t))
        rig.run_to(t)
        rig.chain.command(t, pos, vel)
        sim.command(t, pos, vel)
    rig.run_to(1.7)
    sim.advance(1.7)
    assert len(rig.written) > 50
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
