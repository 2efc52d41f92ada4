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
The pty bridge stamps the driver's bytes when they come off the line, not when it gets to them.

The bridge serves the board in sim_node's process, whose physics holds the interpreter lock
through each step of a catch-up batch: a thread there stamped the bytes after the physics
let go of it (on a loaded machine 20 ms late one read in ten, up to 140 ms), so the frame
acted that much late on the simulated board.
"""

import os
import subprocess
import sys
import time

from snake_driver.boards import SimulatedBoard
from snake_driver.calibration import default_calibration_path, load_calibration
from snake_driver.node_settings import DEFAULT_CALIBRATIONS
from snake_sim.hil.serial_bridge import SerialBridge

NAMES = [f'joint_{i}_{axis}' for axis in ('yaw', 'pitch') for i in range(1, 9)]


def _hold_the_interpreter(seconds):
    # sum() over a range runs in C without letting another thread take the interpreter lock
    # (what a long PyBullet call in the physics thread does), in chunks of about 0.3 s until
    # `seconds` have passed: a chunk sized once could end early on a loaded machine (the
    # sizing run preempted), and then the frame would not come while this process computes.
    t0 = time.perf_counter()
    sum(range(1_000_000))
    n = int(1_000_000 * 0.3 / max(time.perf_counter() - t0, 1e-6))
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        sum(range(n))
    return t0, time.monotonic()


def _bridge(tmp_path):
    cal = load_calibration(default_calibration_path(DEFAULT_CALIBRATIONS['ssc32']), NAMES)
    board = SimulatedBoard('ssc32', cal, baud=115200)
    return SerialBridge(board, str(tmp_path / 'ttySIM'), time.monotonic)


# The driver: another process, which writes one frame at a given steady time and says when.
_WRITER = """
import os, sys, time
fd = os.open(sys.argv[1], os.O_RDWR | os.O_NOCTTY)
time.sleep(max(0.0, float(sys.argv[2]) - time.monotonic()))
t = time.monotonic()
os.write(fd, b'#0P1500#1P1600T20\\r')
print(repr(t), flush=True)
time.sleep(0.5)
"""


def _write_while_busy(bridge):
    """Have the driver write one frame while this process computes; return the times."""
    at = time.monotonic() + 1.0
    writer = subprocess.Popen([sys.executable, '-c', _WRITER, bridge.path, repr(at)],
                              stdout=subprocess.PIPE, text=True)
    time.sleep(max(0.0, at - 0.4 - time.monotonic()))
    # The frame comes while this process computes (the physics' batch): from 0.4 s
    # before it to about 1.2 s after.
    held = _hold_the_interpreter(1.6)
    return held, writer


def test_the_bytes_are_stamped_when_written_while_this_process_is_busy(tmp_path):
    bridge = _bridge(tmp_path)
    try:
        held, writer = _write_while_busy(bridge)
        t_write = float(writer.communicate(timeout=10.0)[0])
        deadline = time.monotonic() + 5.0
        while not bridge.board.board.moves() and time.monotonic() < deadline:
            time.sleep(0.01)
        moves = bridge.board.board.moves()
    finally:
        bridge.close()
    assert held[0] < t_write < held[1] - 0.3, (held, t_write)   # the test did what it says
    assert len(moves) == 1
    # The move acts when its bytes are in: written at t_write, 18 bytes at 115200 baud
    # (1.6 ms), plus the reader's wake-up; not once the interpreter was let go of.
    assert moves[0]['t'] - t_write < 0.1, (moves[0]['t'] - t_write, held[1] - t_write)


def test_pump_puts_what_was_written_on_the_board_before_the_physics_steps(tmp_path):
    # sim_node pumps before each batch of physics steps: the bytes written while this
    # process computed are on the board at once, whichever thread gets the interpreter next.
    bridge = _bridge(tmp_path)
    try:
        held, writer = _write_while_busy(bridge)
        bridge.pump()
        moves = bridge.board.board.moves()
        t_write = float(writer.communicate(timeout=10.0)[0])
    finally:
        bridge.close()
    assert held[0] < t_write < held[1] - 0.3, (held, t_write)
    assert len(moves) == 1 and moves[0]['t'] - t_write < 0.1


def test_replies_still_reach_the_driver_and_close_leaves_nothing_behind(tmp_path):
    bridge = _bridge(tmp_path)
    path = bridge.path
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    try:
        os.write(fd, b'VER\r')
        got, deadline = b'', time.monotonic() + 5.0
        while not got.endswith(b'\r') and time.monotonic() < deadline:
            time.sleep(0.01)
            try:
                os.set_blocking(fd, False)
                got += os.read(fd, 64)
            except BlockingIOError:
                pass
    finally:
        os.close(fd)
        reader = bridge._reader
        bridge.close()
    assert got == b'SSC32-V2.50USB\r'
    assert reader.poll() is not None          # the reader process has ended
    assert not os.path.lexists(path)
