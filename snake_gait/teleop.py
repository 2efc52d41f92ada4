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
Joystick teleop core: joystick axes and buttons to gait commands (no rclpy, no messages).

The node (snake_gait/teleop_node.py) unpacks sensor_msgs/Joy into plain sequences, calls
Teleop.on_joy() on each message and Teleop.on_tick() on a timer, and publishes what they
return. Time is passed in explicitly, in seconds of the node clock; Joy header stamps are
never used, so a bag replayed without --clock behaves like a live pad.

Joystick conventions are those of the joy package: sticks give -1 .. 1 with up and left
positive (joy inverts SDL's axes), buttons give 0 or 1. Output conventions are those of
gait/command (docs/interface.md): omega rad/s (positive = forward), alpha rad
(joint amplitude), gamma rad (positive = turn left, REP-103).
"""

from dataclasses import dataclass
from dataclasses import fields
from dataclasses import replace
import math
import typing

from snake_common.fields import field
from snake_common.fields import ref
from snake_common.fields import validate
from snake_common.renamed import renamed_message
from snake_gait.registry import correction_modes, gait_names, OMEGA_MAX_RAD_S

# The values gait_node accepts for its `gait` and `head_correction` parameters (the names in
# snake_gait.registry).
GAITS = gait_names()
HEAD_CORRECTION_MODES = correction_modes()

# An index of -1 means "not mapped" for every button and axis parameter.
UNUSED = -1
# No game pad has more: a bigger Joy message is refused by its size before it is read.
MAX_JOY_ENTRIES = 256

# Omega at full stick: at most what gait_node accepts (it clamps |omega| to this), rad/s.
SCALE_OMEGA_MAX = OMEGA_MAX_RAD_S

# A d-pad axis (or a stick used as one) counts as pushed beyond this fraction of full travel.
AXIS_PRESS_THRESHOLD = 0.5

BUTTON_FIELDS = ('enable_button', 'enable_turbo_button', 'alpha_up_button',
                 'alpha_down_button', 'gait_button', 'head_correction_button')
AXIS_FIELDS = ('axis_omega', 'axis_gamma', 'axis_alpha')


@dataclass(frozen=True)
class TeleopParams:
    """
    Joystick mapping and timing of the teleop, validated on construction.

    Indices are into sensor_msgs/Joy buttons and axes; -1 means unused. Scales are the
    command at full stick: scale_omega_rad_s and scale_omega_turbo_rad_s, scale_gamma_rad.
    A negative scale inverts the stick. alpha_* in rad. deadzone is a fraction of full
    stick travel in [0, 1). joy_timeout_s: age of the last Joy (node clock) after which
    the teleop stops the snake. publish_rate_hz: how often the command is repeated while
    the deadman is held.

    Raises ValueError naming the field, the value and the allowed range.
    """

    require_enable_button: bool = field(True, 'true: drive only while enable_button (the '
                                        'deadman) or enable_turbo_button is held')
    enable_button: int = field(4, 'index in Joy.buttons of the deadman button', '', UNUSED,
                               63, note='-1 = none')
    enable_turbo_button: int = field(UNUSED, 'index in Joy.buttons of the turbo button (drives '
                                     'at scale_omega_turbo_rad_s; also acts as a deadman)', '',
                                     UNUSED, 63, note='-1 = none')
    axis_omega: int = field(1, 'index in Joy.axes of the stick for omega (stick up = '
                            'positive)', '', UNUSED, 63)
    scale_omega_rad_s: float = field(2.5, 'omega at full stick (negative inverts the stick)',
                                     'rad/s', -SCALE_OMEGA_MAX, SCALE_OMEGA_MAX)
    scale_omega_turbo_rad_s: float = field(3.927, 'omega at full stick with the turbo button '
                                           'held', 'rad/s', -SCALE_OMEGA_MAX, SCALE_OMEGA_MAX)
    axis_gamma: int = field(3, 'index in Joy.axes of the stick for gamma (stick left = '
                            'positive = turn left)', '', UNUSED, 63, note='-1 = none')
    scale_gamma_rad: float = field(0.3, 'gamma at full stick (negative inverts the stick)',
                                   'rad', -math.pi, math.pi)
    alpha_initial_rad: float = field(0.5236, 'alpha sent at start-up', 'rad',
                                     ref('alpha_min_rad', 0.0), ref('alpha_max_rad', math.pi),
                                     read_only=True)
    alpha_step_rad: float = field(0.0873, 'alpha change per press of an alpha button or push '
                                  'of axis_alpha', 'rad', 0.0, math.pi, low_open=True)
    alpha_min_rad: float = field(0.0, 'lowest alpha the buttons reach', 'rad', 0.0, math.pi)
    alpha_max_rad: float = field(1.0472, 'highest alpha the buttons reach', 'rad',
                                 ref('alpha_min_rad', 0.0), math.pi)
    alpha_up_button: int = field(UNUSED, 'index in Joy.buttons of the button that steps alpha '
                                 'up', '', UNUSED, 63, note='-1 = none')
    alpha_down_button: int = field(UNUSED, 'index in Joy.buttons of the button that steps '
                                   'alpha down', '', UNUSED, 63, note='-1 = none')
    axis_alpha: int = field(UNUSED, 'index in Joy.axes of a d-pad axis that steps alpha (up = '
                            '+1 step, down = -1 step, per push beyond half travel)', '', UNUSED,
                            63, note='-1 = none')
    gait_button: int = field(UNUSED, 'index in Joy.buttons of the button that moves gait_node '
                             'to the next gait of gait_cycle', '', UNUSED, 63, note='-1 = none')
    gait_cycle: tuple = field(GAITS, 'gaits the gait_button cycles through, in order',
                              choices=GAITS)
    head_correction_button: int = field(UNUSED, 'index in Joy.buttons of the button that moves '
                                        'gait_node to the next mode of head_correction_cycle',
                                        '', UNUSED, 63, note='-1 = none')
    head_correction_cycle: tuple = field(('off', 'kinematic', 'tuned', 'feedback'),
                                         'head correction modes the head_correction_button '
                                         'cycles through, in order',
                                         choices=HEAD_CORRECTION_MODES)
    deadzone: float = field(0.05, 'stick travel around centre that reads as zero, fraction of '
                            'full travel; the rest is rescaled to 0 .. 1', '', 0.0, 1.0,
                            high_open=True)
    joy_timeout_s: float = field(0.5, 'no Joy message for this long (node clock) while '
                                 'driving -> one stop command', 's', 0.0, 60.0, low_open=True)
    publish_rate_hz: float = field(20.0, 'the command is repeated at this rate while driving, '
                                   'so a steady stick does not trip the gait_node command '
                                   'timeout', 'Hz', 0.0, 1000.0, low_open=True, read_only=True)

    def __post_init__(self):
        validate(self)   # every field's type and range, from its metadata (snake_common.fields)
        if self.axis_omega == UNUSED:
            raise ValueError('axis_omega = -1 is not allowed: it must be an axis index in '
                             '[0, 63] (the stick that drives the snake)')
        if self.require_enable_button and self.enable_button == UNUSED:
            raise ValueError('enable_button = -1 is not allowed while require_enable_button '
                             'is true: it must be a button index in [0, 63]')
        used: dict[int, str] = {}
        for name in BUTTON_FIELDS:
            index = getattr(self, name)
            if name == 'enable_button' and not self.require_enable_button:
                continue
            if index != UNUSED and index in used:
                raise ValueError(f'{name} = {index} is not allowed: button {index} is already '
                                 f'{used[index]}; each button may have one role')
            used[index] = name

    @classmethod
    def from_dict(cls, values):
        """
        Build from a {name: value} dict (e.g. ROS parameters); unknown names raise ValueError.

        Lists become tuples, so the result stays hashable and immutable.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError('unknown teleop parameter(s): ' + ', '.join(
                renamed_message(k) or k for k in unknown))
        clean: dict[str, typing.Any] = {k: tuple(v) if isinstance(v, list) else v
                                        for k, v in values.items()}
        return cls(**clean)


def apply_deadzone(value, deadzone):
    """
    Return a stick value with the deadzone removed and rescaled to keep full travel.

    value is clamped to [-1, 1] first; |value| <= deadzone gives 0.0; beyond it the output
    rises linearly from 0 to +-1, so no step appears at the edge of the deadzone.
    """
    v = max(-1.0, min(1.0, float(value)))
    if abs(v) <= deadzone:
        return 0.0
    return math.copysign((abs(v) - deadzone) / (1.0 - deadzone), v)


def next_in_cycle(current, cycle):
    """Return the entry of cycle after current (wrapping), or cycle[0] if current is not in it."""
    cycle = tuple(cycle)
    if current in cycle:
        return cycle[(cycle.index(current) + 1) % len(cycle)]
    return cycle[0]


@dataclass(frozen=True)
class Command:
    """One gait/command: omega rad/s, alpha rad, gamma rad."""

    omega: float
    alpha: float
    gamma: float

    NAMES = ('omega', 'alpha', 'gamma')

    def values(self):
        """Return (omega, alpha, gamma) in the order of Command.NAMES."""
        return (self.omega, self.alpha, self.gamma)


@dataclass(frozen=True)
class Problem:
    """Something the node must report: key (what to throttle on), level, message."""

    key: str
    level: str  # 'warn' or 'error'
    message: str


@dataclass(frozen=True)
class Output:
    """
    What the node must do after a Joy message or a tick.

    command: publish it on gait/command (None: publish nothing). cycle_gait /
    cycle_head_correction: ask gait_node to move its parameter to the next entry of the
    cycle. problems: report them (throttled by key).
    """

    command: typing.Optional[Command] = None
    cycle_gait: bool = False
    cycle_head_correction: bool = False
    problems: tuple = ()


class Teleop:
    """
    The teleop state machine: deadman, turbo, alpha steps, mode buttons, watchdog.

    Publishing rules: while the deadman (or the turbo button) is held, every Joy message
    and every tick gives a command, at most one per half tick period from ticks. Releasing
    the deadman gives one stop command (omega 0, gamma 0), then nothing. No Joy for longer
    than joy_timeout_s while driving gives one stop command, then nothing until a Joy
    message comes back. Buttons act on their rising edge.
    """

    def __init__(self, params):
        """Start stopped and silent, with alpha = params.alpha_initial_rad."""
        self._params = params
        self._alpha = params.alpha_initial_rad
        self._active = False
        self._last_command = None
        self._last_joy_s = None
        self._last_publish_s = None
        self._pressed = {}
        self._alpha_axis_zone = 0

    @property
    def params(self):
        """Return the TeleopParams in force."""
        return self._params

    @property
    def alpha(self):
        """Return the alpha the teleop sends, rad, within [alpha_min_rad, alpha_max_rad]."""
        return self._alpha

    @property
    def active(self):
        """Return True while the teleop is driving (deadman held, Joy fresh)."""
        return self._active

    def set_params(self, params):
        """Apply new parameters from the next message or tick on; alpha is clamped to them."""
        self._params = params
        self._alpha = min(max(self._alpha, params.alpha_min_rad), params.alpha_max_rad)

    def on_joy(self, axes, buttons, now_s):
        """
        Process one Joy message (axes: floats, buttons: ints) that arrived at now_s.

        A message with a NaN or infinite axis is reported and otherwise ignored, as if it
        had not arrived (it does not feed the watchdog). An index beyond the message is
        reported, naming the parameter, and reads as a released button or a centred axis.
        Returns an Output.
        """
        p = self._params
        if len(axes) > MAX_JOY_ENTRIES or len(buttons) > MAX_JOY_ENTRIES:
            return Output(problems=(Problem(
                'size', 'warn', f'ignoring a Joy message with {len(axes)} axes and '
                f'{len(buttons)} buttons: more than any game pad has ({MAX_JOY_ENTRIES})'),))
        bad = [(i, a) for i, a in enumerate(axes) if not math.isfinite(a)]
        if bad:
            listed = ', '.join(f'axes[{i}] = {a}' for i, a in bad[:4]) + \
                (f' and {len(bad) - 4} more' if len(bad) > 4 else '')
            return Output(problems=(Problem(
                'axes', 'warn', f'ignoring a Joy message with non-finite axes ({listed}); '
                'the snake stops if no valid message comes within joy_timeout_s = '
                f'{p.joy_timeout_s:g} s'),))
        self._clock_guard(now_s)
        self._last_joy_s = now_s
        problems = []

        def button(name):
            index = getattr(p, name)
            if index == UNUSED:
                return False
            if index >= len(buttons):
                problems.append(_beyond(name, index, 'buttons', len(buttons),
                                        'treated as released'))
                return False
            return bool(buttons[index])

        def axis(name):
            index = getattr(p, name)
            if index == UNUSED:
                return 0.0
            if index >= len(axes):
                problems.append(_beyond(name, index, 'axes', len(axes), 'treated as centred'))
                return 0.0
            return float(axes[index])

        def rising(name):
            now_pressed = button(name)
            before = self._pressed.get(name, False)
            self._pressed[name] = now_pressed
            return now_pressed and not before

        turbo = button('enable_turbo_button')
        enabled = turbo or (button('enable_button') if p.require_enable_button else True)

        step = 0
        if rising('alpha_up_button'):
            step += 1
        if rising('alpha_down_button'):
            step -= 1
        if p.axis_alpha != UNUSED:
            value = axis('axis_alpha')
            zone = (1 if value > AXIS_PRESS_THRESHOLD else
                    -1 if value < -AXIS_PRESS_THRESHOLD else 0)
            if zone != 0 and zone != self._alpha_axis_zone:
                step += zone
            self._alpha_axis_zone = zone
        if step:
            self._alpha = min(max(self._alpha + step * p.alpha_step_rad, p.alpha_min_rad),
                              p.alpha_max_rad)
        cycle_gait = rising('gait_button')
        cycle_head_correction = rising('head_correction_button')

        command = None
        if enabled:
            scale = p.scale_omega_turbo_rad_s if turbo else p.scale_omega_rad_s
            omega = scale * apply_deadzone(axis('axis_omega'), p.deadzone)
            gamma = p.scale_gamma_rad * apply_deadzone(axis('axis_gamma'), p.deadzone)
            command = Command(omega, self._alpha, gamma)
            self._active = True
        elif self._active:
            command = self._stop()
        if command is not None:
            self._last_command = command
            self._last_publish_s = now_s
        return Output(command, cycle_gait, cycle_head_correction, tuple(problems))

    def on_tick(self, now_s):
        """Run the watchdog and the repeat at time now_s; returns an Output."""
        if not self._active:
            return Output()
        self._clock_guard(now_s)
        age_s = now_s - self._last_joy_s
        if age_s > self._params.joy_timeout_s:
            command = self._stop()
            self._last_command = command
            self._last_publish_s = now_s
            return Output(command, problems=(Problem(
                'joy_timeout', 'warn', f'no Joy message for {age_s:.2f} s (joy_timeout_s = '
                f'{self._params.joy_timeout_s:g} s): sent a stop command'),))
        # Joy messages also publish, so a tick repeats the command only when they are
        # slower than the publish rate; half a period of slack absorbs timer jitter.
        if now_s - self._last_publish_s >= 0.5 / self._params.publish_rate_hz:
            assert self._last_command is not None      # active: a command was sent
            command = replace(self._last_command, alpha=self._alpha)
            self._last_command = command
            self._last_publish_s = now_s
            return Output(command)
        return Output()

    def _stop(self):
        self._active = False
        return Command(0.0, self._alpha, 0.0)

    def _clock_guard(self, now_s):
        # A clock that jumps back (a bag looping with --clock, a sim reset) must not make
        # the last message look like it comes from the future and never expire.
        if self._last_joy_s is not None and now_s < self._last_joy_s:
            self._last_joy_s = now_s
        if self._last_publish_s is not None and now_s < self._last_publish_s:
            self._last_publish_s = now_s


def _beyond(name, index, what, count, effect):
    valid = f'0 .. {count - 1}' if count else 'none'
    return Problem(name, 'error',
                   f'{name} = {index} is beyond the {count} {what} of the received Joy message '
                   f'(valid indices: {valid}); {effect}. Check that the teleop config '
                   '(joy_config) matches this controller and joy node.')
