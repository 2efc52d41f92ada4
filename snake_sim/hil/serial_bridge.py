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
driver is given), and serves the master: every read is fed to the board stamped with the
board's time at which the bytes came off the line (clock: sim_node gives the steady wall
clock, which never jumps back, and reads the targets at the wall instant of its sim time),
and the replies (position read-back, version, heartbeat, battery) are written back. The
driver's bytes therefore meet the same board model, line time and move interpolation as on
the robot; the servos follow the board's output pulses through the calibration (pulse ->
angle). A reply is written when the board would have sent its last byte (the command's
line time, then the reply's).

The bytes are read and stamped by a small reader process of its own (the master's reading
end is passed to it), not by a thread of the simulation's process: there a read waits for
the interpreter lock, which the physics holds through each step of a catch-up batch, and on
a loaded machine the bytes were stamped 20 ms late one read in ten and up to 140 ms late, so
that each such frame acted that much late on the board (a staircase in the servos' targets
that no robot's controller, which takes the bytes off its UART, has). The reader stamps each
read with time.monotonic() (the steady clock) and passes (stamp, bytes) through a pipe to the
bridge's thread, which feeds the board at that time on clock (the same clock rate: clock()
minus time.monotonic() is constant).
Bytes that arrive in one read share its time: a pty delivers what the driver wrote since
the last read at once (the line time the board adds spreads them again, 10 bits a byte at
its baud rate).
"""

import os
import select
import struct
import subprocess
import sys
import threading
import time
import tty
import typing

from snake_driver.boards import SimulatedBoard

MAX_REPLY_WAIT_S = 1.0
# A record on the reader's pipe: the read's time.monotonic() (s) and its length, then the bytes.
_RECORD = struct.Struct('<dI')
# The reader process: reads the pty master (fd argv[1]) as soon as bytes are there, stamps
# each read, writes (stamp, length, bytes) to the pipe (fd argv[2]); ends when the pipe is
# closed (the bridge closed) or its parent is gone; EIO while the driver has the port closed.
# Ctrl-C (SIGINT to the process group) is its parent's to handle: ignored here.
_READER = """
import os, select, signal, struct, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
master, out, parent = int(sys.argv[1]), int(sys.argv[2]), os.getppid()
rec = struct.Struct('<dI')
while os.getppid() == parent:
    try:
        ready = select.select([master], [], [], 0.05)[0]
    except (OSError, ValueError):
        break
    if not ready:
        continue
    try:
        data = os.read(master, 4096)
    except OSError:
        time.sleep(0.01)
        continue
    t = time.monotonic()
    if data:
        try:
            os.write(out, rec.pack(t, len(data)) + data)
        except OSError:
            break
"""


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
        self._pipe_r, pipe_w = os.pipe()
        try:
            self._reader = subprocess.Popen(
                [sys.executable, '-I', '-S', '-c', _READER, str(self._master), str(pipe_w)],
                pass_fds=(self._master, pipe_w), stdin=subprocess.DEVNULL)
        finally:
            os.close(pipe_w)
        self._thread = threading.Thread(target=self._serve, daemon=True, name='serial-bridge')
        self._thread.start()

    def _records(self) -> typing.Iterator[tuple[float, bytes]]:
        # (time.monotonic() of the read, bytes) from the reader's pipe, as they come.
        buf = b''
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._pipe_r], [], [], 0.01)
            except (OSError, ValueError):
                return
            if not ready:
                continue
            try:
                chunk = os.read(self._pipe_r, 65536)
            except OSError:
                return
            if not chunk:
                return          # the reader ended
            buf += chunk
            while len(buf) >= _RECORD.size:
                t, n = _RECORD.unpack_from(buf)
                if len(buf) < _RECORD.size + n:
                    break
                yield t, buf[_RECORD.size:_RECORD.size + n]
                buf = buf[_RECORD.size + n:]

    def _serve(self) -> None:
        for t_read, data in self._records():
            with self._lock:
                # On the board's clock: the read's steady time, not when this thread got to it.
                now = self.clock() - (time.monotonic() - t_read)
                reply = self.board.feed(data, now)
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
        """Stop serving and the reader, close the pty and remove the symlink."""
        self._stop.set()
        self._thread.join(2.0)
        self._reader.terminate()
        try:
            self._reader.wait(2.0)
        except subprocess.TimeoutExpired:
            self._reader.kill()
            self._reader.wait()
        for fd in (self._master, self._slave, self._pipe_r):
            try:
                os.close(fd)
            except OSError:
                pass
        if os.path.islink(self.path):
            os.unlink(self.path)
