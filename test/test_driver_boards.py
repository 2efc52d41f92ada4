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
The board models (snake_driver.boards) on their own clock: line time, moves, pulse period.

The bytes come from the driver's own encoders (snake_driver.protocols), so these are the
frames the real driver sends; the times are explicit (no wall clock).
"""

import math

import pytest

from snake_driver import boards
from snake_driver.calibration import Calibration, JointCalibration
from snake_driver.protocols import make_protocol


def test_line_time_delays_a_command_by_its_bytes_at_the_baud_rate():
    p = make_protocol('ssc32')
    frame = p.encode_move([(0, 1500.0)], None)
    board = boards.Ssc32Board(baud=9600)
    board.feed(frame, 1.0)
    done = 1.0 + len(frame) * 10 / 9600
    assert board.pulse_us(0, done - 1e-4) == 0.0
    assert board.pulse_us(0, done + 1e-6) == 1500.0
    # A second frame written while the first is still on the line queues behind it.
    frame2 = p.encode_move([(0, 1600.0)], None)
    board.feed(frame2, 1.0)
    assert board.pulse_us(0, done + 1e-6) == 1500.0
    assert board.pulse_us(0, done + len(frame2) * 10 / 9600 + 1e-6) == 1600.0


def test_ssc32_group_move_arrives_together_and_s_limits_the_slowest():
    board = boards.Ssc32Board()
    board.feed(b'#0P1000#1P1000\r', 0.0)
    board.feed(b'#0P2000#1P1200T500\r', 1.0)
    assert board.pulse_us(0, 1.25) == pytest.approx(1500.0)
    assert board.pulse_us(1, 1.25) == pytest.approx(1100.0)
    assert board.feed(b'Q\r', 1.25) == b'+' and board.feed(b'Q\r', 1.5) == b'.'
    # S500 on a 1000 us move: 2 s, longer than T, and the other channel waits for it.
    board.feed(b'#0P1000S500#1P1000T500\r', 2.0)
    assert board.pulse_us(0, 3.0) == pytest.approx(1500.0)
    assert board.pulse_us(1, 3.0) == pytest.approx(1100.0)
    assert board.pulse_us(1, 4.0) == 1000.0
    assert board.feed(b'QP0 QP1\r', 4.0) == bytes([100, 100])


def test_maestro_speed_and_acceleration_in_the_user_guide_units():
    p = make_protocol('maestro')
    board = boards.MaestroBoard()
    board.feed(p.encode_move([(0, 1000.0)], None), 0.0)
    board.feed(bytes([0x87, 0, 40, 0]), 0.0)        # 40 x 0.25 us / 10 ms = 1000 us/s
    board.feed(p.encode_move([(0, 2000.0)], None), 1.0)
    assert board.pulse_us(0, 1.5) == pytest.approx(1500.0)
    assert board.pulse_us(0, 2.0) == 2000.0
    # Acceleration 8: 8 x 0.25 us / 10 ms per 80 ms = 1 quarter-us per 10 ms per 10 ms.
    board.feed(bytes([0x89, 0, 8, 0]), 3.0)
    board.feed(p.encode_move([(0, 1000.0)], None), 3.0)
    # After 0.3 s (30 ticks, below the speed limit of 40): 30 * 31 / 2 quarter-us.
    assert board.pulse_us(0, 3.3) == pytest.approx(2000.0 - 30 * 31 / 2 / 4.0)
    # Then at the speed limit: 40 quarter-us a tick, 100 us in 0.1 s.
    assert board.pulse_us(0, 3.6) - board.pulse_us(0, 3.7) == pytest.approx(100.0)
    reply = board.feed(bytes([0x93]), 3.7)
    assert reply == b'\x01'
    # It stops at the target, not past it, and reports it has.
    assert board.pulse_us(0, 10.0) == 1000.0 and board.feed(bytes([0x93]), 10.0) == b'\x00'
    q = board.feed(bytes([0x90, 0]), 10.0)
    assert q[0] | (q[1] << 8) == 4000


def test_lsc_move_time_and_battery():
    p = make_protocol('lsc')
    board = boards.LscBoard(baud=9600)
    board.feed(p.encode_move([(1, 1000.0), (2, 1000.0)], 0), 0.0)
    frame = p.encode_move([(1, 2000.0), (2, 1500.0)], 200)
    board.feed(frame, 1.0)
    t0 = 1.0 + len(frame) * 10 / 9600
    assert board.pulse_us(1, t0 + 0.1) == pytest.approx(1500.0)
    assert board.pulse_us(2, t0 + 0.1) == pytest.approx(1250.0)
    assert board.pulse_us(1, t0 + 0.2) == 2000.0
    hb = p.heartbeat([1])
    assert hb.decode(board.feed(hb.request, 2.0)).battery_mv == 7400


def test_lx16a_move_time_write_and_position_read():
    p = make_protocol('lx16a')
    board = boards.Lx16aBoard(ids=(1, 2), start=500)
    board.feed(p.encode_move([(1, 1500.0)], 0), 0.0)
    board.feed(p.encode_move([(1, 1900.0)], 100), 1.0)
    assert board.pulse_us(1, 1.05) == pytest.approx(1700.0)
    (q,) = p.readback([1])
    assert q.decode(board.feed(q.request, 1.05)).pulses == {1: 1700.0}
    assert board.loaded == {1: True, 2: False}
    board.feed(p.encode_release([1]), 2.0)
    assert board.loaded[1] is False and board.pulse_us(1, 3.0) == 1900.0


def test_pulse_period_holds_the_width_until_the_next_pulse():
    board = boards.Ssc32Board(pulse_period_s=0.02)
    board.feed(b'#0P1500\r', 0.0)
    board.feed(b'#0P1600\r', 0.105)
    assert board.pulse_us(0, 0.115) == 1500.0     # the pulse that began at 0.10 s
    assert board.pulse_us(0, 0.120) == 1600.0


def test_the_pulse_train_starts_at_its_own_phase():
    # A board's 20 ms pulses start when its own clock says, not with the host's ticks: in
    # the simulation they did start at 0 with the gait's 50 Hz ticks, the one alignment the
    # in-process figures measured (the thesis gait's period is 80 pulses: it never changes).
    board = boards.Ssc32Board(pulse_period_s=0.02, pulse_phase_s=0.005)
    board.feed(b'#0P1500\r', 0.0)
    board.feed(b'#0P1600\r', 0.101)
    assert board.pulse_start_s(0.104) == pytest.approx(0.085)
    assert board.pulse_us(0, 0.104) == 1500.0     # the pulse that began at 0.085 s
    assert board.pulse_us(0, 0.105) == 1600.0     # the next began at 0.105 s
    assert boards.Ssc32Board(pulse_period_s=0.02).pulse_us(0, 0.0) == 0.0
    with pytest.raises(ValueError, match='pulse_phase_s'):
        boards.Ssc32Board(pulse_period_s=0.02, pulse_phase_s=math.nan)


def test_a_late_query_of_an_earlier_time_sees_the_earlier_motion():
    board = boards.Ssc32Board()
    board.feed(b'#0P1000\r', 0.0)
    board.feed(b'#0P2000T1000\r', 1.0)
    board.feed(b'#0P1000T1000\r', 1.5)
    assert board.pulse_us(0, 1.25) == pytest.approx(1250.0)
    assert board.pulse_us(0, 2.0) == pytest.approx(1250.0)


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lsc', 'lx16a'])
def test_simulated_board_turns_the_driver_frames_into_joint_angles(protocol):
    joints = tuple(JointCalibration(f'j{k}', channel=k + 1) for k in range(3))
    cal = Calibration(joints)
    sim = boards.SimulatedBoard(protocol, cal)
    p = make_protocol(protocol)
    before = sim.joint_targets(0.0)
    if protocol in ('ssc32', 'maestro', 'lsc'):
        assert all(math.isnan(a) for a in before)    # no pulses yet: the servos are limp
    angles = [0.2, -0.1, 0.0]
    frame = p.encode_init([(j.channel, j.pulse_us(a)) for j, a in zip(joints, angles)],
                          [1e5] * 3)
    sim.feed(frame, 1.0)
    got = sim.joint_targets(2.0)
    assert got == pytest.approx(angles, abs=p.resolution_us / joints[0].us_per_rad)
