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
    ...  bridge.step_targets(board_time_s, step_s)         # every physics step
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
minus time.monotonic() is constant); pump() feeds what has come so far from any thread
(sim_node calls it before each batch of physics steps).
Bytes that arrive in one read share its time: a pty delivers what the driver wrote since
the last read at once (the line time the board adds spreads them again, 10 bits a byte at
its baud rate).
"""

import collections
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
        os.set_blocking(self._pipe_r, False)
        self._pipe_lock = threading.Lock()
        self._buf = b''
        self._reader_done = False
        self._replies: collections.deque[tuple[float, bytes]] = collections.deque()
        try:
            self._reader = subprocess.Popen(
                [sys.executable, '-I', '-S', '-c', _READER, str(self._master), str(pipe_w)],
                pass_fds=(self._master, pipe_w), stdin=subprocess.DEVNULL)
        finally:
            os.close(pipe_w)
        self._thread = threading.Thread(target=self._serve, daemon=True, name='serial-bridge')
        self._thread.start()

    def pump(self) -> None:
        """
        Feed the board every read the reader has passed on so far (at its stamp), now.

        The bridge's thread does this as the reads come; sim_node also calls it before each
        batch of physics steps, so that a batch never steps past bytes already written
        because that thread had not had the interpreter yet. Replies are written by the
        bridge's thread when due.
        """
        with self._pipe_lock:
            while True:
                try:
                    chunk = os.read(self._pipe_r, 65536)
                except BlockingIOError:
                    break
                except OSError:
                    chunk = b''
                if not chunk:
                    self._reader_done = True     # the reader ended
                    break
                self._buf += chunk
            while len(self._buf) >= _RECORD.size:
                t_read, n = _RECORD.unpack_from(self._buf)
                if len(self._buf) < _RECORD.size + n:
                    break
                data = self._buf[_RECORD.size:_RECORD.size + n]
                self._buf = self._buf[_RECORD.size + n:]
                with self._lock:
                    # On the board's clock: the read's steady time, not when it was fed.
                    reply = self.board.feed(data, self.clock() - (time.monotonic() - t_read))
                    self.bytes_in += len(data)
                    if reply:
                        self._replies.append((self.board.board.reply_done_s, reply))

    def _serve(self) -> None:
        while not self._stop.is_set() and not self._reader_done:
            with self._lock:
                due = self._replies[0][0] if self._replies else None
            wait_s = 0.01 if due is None else min(0.01, max(0.0, due - self.clock()))
            try:
                select.select([self._pipe_r], [], [], wait_s)
            except (OSError, ValueError):
                return
            self.pump()
            while True:
                with self._lock:
                    if not self._replies:
                        break
                    due, reply = self._replies[0]
                    # On the host's side once the board has sent its last byte (a reply due
                    # implausibly far ahead goes at once).
                    if 0.0 < due - self.clock() < MAX_REPLY_WAIT_S:
                        break
                    self._replies.popleft()
                try:
                    os.write(self._master, reply)
                    self.bytes_out += len(reply)
                except OSError:
                    pass

    def step_targets(self, t_s: float, step_s: float) -> list[float]:
        """Return the joints' mean angle targets over a step from t_s, rad (NaN: no pulse)."""
        with self._lock:
            return self.board.step_targets(t_s, step_s)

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
