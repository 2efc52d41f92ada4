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
Servo controller emulators on a real pseudo-terminal, for the driver tests and bench.

The device models live in the product (snake_driver.boards, which the simulation also
uses); these names re-export them with the driver tests' defaults (no line time, a
continuous pulse width). Each parses the bytes exactly as its vendor's manual describes,
tracks every servo's position over time, answers queries, and can be reset. PtyPort puts
one on the master side of a pty and exposes the slave through a symlink, so a test can
unplug (close the master, delete the symlink) and replug it.
"""

from emulators.lsc import LscEmulator
from emulators.lx16a import Lx16aEmulator
from emulators.maestro import MaestroEmulator
from emulators.pty_port import PtyPort, wait_for
from emulators.ssc32 import Ssc32Emulator

__all__ = ['LscEmulator', 'Lx16aEmulator', 'MaestroEmulator', 'PtyPort', 'Ssc32Emulator',
           'make_emulator', 'wait_for']


def make_emulator(protocol, **kwargs):
    """Return a fresh emulator for a snake_driver protocol name."""
    return {'ssc32': Ssc32Emulator, 'maestro': MaestroEmulator, 'lsc': LscEmulator,
            'lx16a': Lx16aEmulator}[protocol](**kwargs)
