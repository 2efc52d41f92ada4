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
The simulation behind a serial line: a pty the real driver_node opens (no rclpy).

    board = SimulatedBoard('ssc32', calibration)          # snake_driver.boards
    bridge = SerialBridge(board, '/tmp/snake_servo', clock)
    ...  bridge.joint_targets(board_time_s)                # every physics step
    bridge.close()

SerialBridge makes a pseudo-terminal, puts a symlink to its slave at path (the `port` the
driver is given), and serves the master on its own thread: every read is fed to the board
stamped with clock() (the board's time: sim_node gives the steady wall clock, which never
jumps back, and reads the targets at the wall instant of its sim time), and the replies
(position read-back, version, heartbeat, battery) are written back. The driver's bytes
therefore meet the same board model, line time and move interpolation as on the robot;
the servos follow the board's output pulses through the calibration (pulse -> angle).
A reply is written when the board would have sent its last byte (the command's line time,
then the reply's).
Bytes that arrive in one read share its time: a pty delivers what the driver wrote since
the last read at once (the line time the board adds spreads them again, 10 bits a byte at
its baud rate).
"""

import os
import select
import threading
import tty
import typing

from snake_driver.boards import SimulatedBoard

MAX_REPLY_WAIT_S = 1.0


class SerialBridge:
    """A SimulatedBoard served on a pty whose slave is reached through a symlink at path."""

    def __init__(self, board: SimulatedBoard, path: str,
                 clock: typing.Callable[[], float]) -> None:
        """Create the pty and the symlink, and start serving (OSError if path is taken)."""
        self.board = board
        self.path = str(path)
        self.clock = clock
        self.bytes_in = 0
        self.bytes_out = 0
        self._lock = threading.Lock()
        if os.path.lexists(self.path) and not os.path.islink(self.path):
            raise OSError(f'serial_port {self.path!r} exists and is not a symlink: not '
                          'replacing it')
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)     # no echo, no CR/LF translation before the driver opens it
        tty.setraw(self._master)
        if os.path.lexists(self.path):
            os.unlink(self.path)
        os.symlink(os.ttyname(self._slave), self.path)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True, name='serial-bridge')
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._master], [], [], 0.01)
            except (OSError, ValueError):
                return
            if not ready:
                continue
            try:
                data = os.read(self._master, 4096)
            except OSError:
                self._stop.wait(0.01)   # EIO while the driver has the port closed
                continue
            if not data:
                continue
            with self._lock:
                reply = self.board.feed(data, self.clock())
                self.bytes_in += len(data)
                done_s = self.board.board.reply_done_s
            if reply:
                # The reply is on the host's side once the board has sent its last byte.
                wait_s = done_s - self.clock()
                if 0.0 < wait_s < MAX_REPLY_WAIT_S:
                    self._stop.wait(wait_s)
                try:
                    os.write(self._master, reply)
                    self.bytes_out += len(reply)
                except OSError:
                    pass

    def joint_targets(self, t_s: float) -> list[float]:
        """Return the joints' angle targets at board time t_s, rad (NaN: no pulse)."""
        with self._lock:
            return self.board.joint_targets(t_s)

    def close(self) -> None:
        """Stop serving, close the pty and remove the symlink."""
        self._stop.set()
        self._thread.join(2.0)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        if os.path.islink(self.path):
            os.unlink(self.path)
