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
driver_node's parameters, declared once in dataclass field metadata (snake_common.fields).

Pure: driver_node declares its parameters from it (dotted names such as
reconnect.min_backoff_s come from ros_name) and tools/param_tables.py writes the
docs/driver.md table from it.
"""

import dataclasses

from snake_common.body import body_field
from snake_common.fields import field, validate
from snake_driver.calibration import SEED_CALIBRATION
from snake_driver.protocols import PROTOCOLS
from snake_driver.servos import PROFILES as SERVO_PROFILES

# The packaged calibration used when calibration_file is empty, per protocol: the seed
# robot's servos numbered as that controller numbers them (LSC-16 ports from 1; LX-16A
# servo IDs from 1 with the LX-16A's own pulse scale).
DEFAULT_CALIBRATIONS = {'ssc32': SEED_CALIBRATION, 'maestro': SEED_CALIBRATION,
                        'lsc': 'seed_robot_lsc16.yaml', 'lx16a': 'seed_robot_lx16a.yaml'}
ON_TIMEOUT = ('hold', 'neutral')
ON_SHUTDOWN = ('neutral', 'release')


@dataclasses.dataclass(frozen=True)
class DriverSettings:
    """Everything driver_node is configured with (the link's part becomes a LinkConfig)."""

    n_segments: int = body_field('n_segments')      # snake_common.body
    port: str = field('/dev/ttyUSB0', 'serial device of the servo controller (a stable '
                      '/dev/serial/by-id/... path is best)', read_only=True)
    baud: int = field(115200, 'serial line speed (the LSC boards ship at 9600)', 'bit/s', 300,
                      10_000_000, read_only=True)
    protocol: str = field('ssc32', 'servo controller protocol', choices=PROTOCOLS,
                          read_only=True)
    calibration_file: str = field(
        '', 'calibration YAML (channel, neutral, direction, scale, limits per joint)',
        note='empty = the packaged one for the protocol: config/calibration/'
        + ', '.join(f'{v} ({k})' for k, v in DEFAULT_CALIBRATIONS.items()), read_only=True)
    servo_class: str = field(
        'none', "the servos' class (docs/hardware.md): every frame adds its backlash "
        'inverse, half its play plus half its deadband in the direction of motion',
        choices=('none',) + tuple(SERVO_PROFILES), read_only=True,
        note='none = no compensation')
    frame_rate_hz: float = field(50.0, 'frames sent per second at most (the line may carry '
                                 'fewer); each frame moves in one frame period', 'Hz', 0.5,
                                 1000.0, read_only=True)
    command_extrapolation_s: float = field(
        0.05, "how far past the frames' lead (line, board, move time) a stamped command is "
        'followed by its velocity (the actuation chain)', 's', 0.0, 1.0,
        note='0.0 = up to the lead only')
    command_timeout_s: float = field(0.5, 'no joint_commands for this long means the '
                                     'commander is gone (then on_timeout applies)', 's', 0.0,
                                     3600.0, note='0.0 disables, else at least 0.01 s',
                                     min_on=0.01)
    on_timeout: str = field('hold', 'on a command timeout: hold (keep the last targets) or '
                            'neutral (ease to neutral at ease_speed_rad_s)', choices=ON_TIMEOUT)
    on_shutdown: str = field('neutral', 'on shutdown (Ctrl-C): neutral (ease to neutral) or '
                             'release (ease to neutral, then stop the pulses)',
                             choices=ON_SHUTDOWN)
    ease_speed_rad_s: float = field(1.0, 'joint speed when easing to neutral (timeout, '
                                    'shutdown)', 'rad/s', 0.01, 20.0)
    shutdown_timeout_s: float = field(3.0, 'longest wait for the ease to neutral at shutdown',
                                      's', 0.0, 60.0)
    readback: bool = field(True, 'read servo positions back where the protocol can, and '
                           'publish them as joint_states (else joint_states are what was '
                           'sent)', read_only=True)
    query_rate_hz: float = field(10.0, 'heartbeat / read-back queries per second', 'Hz', 0.0,
                                 200.0, note='0.0 = none', read_only=True)
    reply_timeout_s: float = field(0.1, 'longest wait for a reply from the controller', 's',
                                   0.001, 5.0, read_only=True)
    reconnect_min_backoff_s: float = field(
        0.5, 'first wait before reopening a missing port (doubles up to '
        'reconnect.max_backoff_s)', 's', 0.01, 60.0, read_only=True,
        ros_name='reconnect.min_backoff_s')
    reconnect_max_backoff_s: float = field(
        5.0, 'longest wait between attempts to reopen the port', 's', 0.01, 600.0,
        read_only=True, ros_name='reconnect.max_backoff_s')
    maestro_device_number: int = field(
        -1, 'Pololu Maestro: -1 = compact protocol; 0..127 = Pololu protocol with this device '
        'number (daisy-chained boards)', '', -1, 127, read_only=True,
        ros_name='maestro.device_number')
    maestro_set_multiple: bool = field(
        True, 'Pololu Maestro: use Set Multiple Targets (Mini Maestro 12/18/24 only; false for '
        'the Micro Maestro 6)', read_only=True, ros_name='maestro.set_multiple')
    joint_states_rate_hz: float = field(50.0, 'joint_states publish rate', 'Hz', 1.0, 1000.0,
                                        read_only=True)
    diagnostics_rate_hz: float = field(1.0, 'diagnostics publish rate', 'Hz', 1.0 / 60.0, 20.0,
                                       read_only=True)
    autostart: bool = field(False, 'configure and activate at start, so the servos follow '
                            'joint_commands at once (false: wait unconfigured, port closed, '
                            'for the lifecycle transitions, e.g. `ros2 lifecycle set`); '
                            'robot.launch.py sets it true', read_only=True)

    def __post_init__(self):
        validate(self)
