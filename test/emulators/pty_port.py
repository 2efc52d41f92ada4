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

"""A pseudo-terminal whose master side an emulator serves; the slave is reached by a symlink."""

import os
import select
import threading
import time
import tty


class PtyPort:
    """
    Serves device (an emulator) on a pty; path is a symlink to the slave (the 'port').

    unplug() closes the master (the driver's reads and writes then fail with EIO, like a USB
    adapter pulled out) and deletes the symlink; replug() makes a new pty at the same path,
    by default power-cycling the device (reset) as a real unplug would.
    """

    def __init__(self, device, path):
        """Create the pty and start serving."""
        self.device = device
        self.path = str(path)
        self.rx_log = []          # (monotonic time, bytes) of everything the driver sent
        self._lock = threading.Lock()
        self._server = None
        self._idle_t = 0.0     # when the server last found nothing left to read
        self._plug()

    def _plug(self):
        master, slave = os.openpty()
        tty.setraw(slave)        # no echo, no CR/LF translation before the driver opens it
        tty.setraw(master)
        if os.path.lexists(self.path):
            os.unlink(self.path)
        os.symlink(os.ttyname(slave), self.path)
        stop = threading.Event()
        thread = threading.Thread(target=self._serve, args=(master, stop), daemon=True,
                                  name='pty-emulator')
        self._server = (master, slave, stop, thread)
        thread.start()

    def _serve(self, master, stop):
        while not stop.is_set():
            try:
                ready, _, _ = select.select([master], [], [], 0.01)
            except (OSError, ValueError):
                return
            if not ready:
                self._idle_t = time.monotonic()
                continue
            try:
                data = os.read(master, 4096)
            except OSError:
                # EIO while no slave is open; wait for the driver to open it again.
                stop.wait(0.01)
                continue
            if not data:
                continue
            now = time.monotonic()
            with self._lock:
                self.rx_log.append((now, data))
                reply = self.device.feed(data, now)
            if reply:
                try:
                    os.write(master, reply)
                except OSError:
                    pass

    def settle(self, timeout_s=5.0):
        """
        Wait until the device has taken every byte written so far; True if it did.

        A real controller reads its line as the bytes arrive; the emulator's thread may be
        descheduled for tens of ms on a loaded machine, so a test that looks at the device
        right after the driver wrote must first let it catch up.
        """
        asked = time.monotonic()
        deadline = asked + timeout_s
        while time.monotonic() < deadline:
            if self._idle_t > asked:
                return True
            time.sleep(0.005)
        return False

    @property
    def plugged(self):
        """Return True while the pty exists."""
        return self._server is not None

    def unplug(self):
        """Pull the cable: stop serving, close both ends, delete the symlink."""
        if self._server is None:
            return
        master, slave, stop, thread = self._server
        self._server = None
        stop.set()
        thread.join(2.0)
        for fd in (master, slave):
            try:
                os.close(fd)
            except OSError:
                pass
        if os.path.lexists(self.path):
            os.unlink(self.path)

    def replug(self, reset=True):
        """Plug back in (a new pty at the same path); reset=True power-cycles the device."""
        if self._server is not None:
            return
        if reset:
            with self._lock:
                self.device.reset()
        self._plug()

    def reset_device(self):
        """Power-cycle the device (a brown-out) without touching the cable."""
        with self._lock:
            self.device.reset()

    def rx_bytes(self):
        """Return everything the driver sent, concatenated."""
        with self._lock:
            return b''.join(d for _t, d in self.rx_log)

    def close(self):
        """Unplug for good."""
        self.unplug()


def wait_for(pred, timeout_s=3.0):
    """Poll pred() every 5 ms until it is true or timeout_s passes; return its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.005)
    return bool(pred())
