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
Keyboard control of the gait in the PyBullet window (snake-sim --gui).

Two layers, in the package's style:

- KeyboardTeleop, the pure core: key events in PyBullet's format ({key code: state bits},
  what BulletClient.getKeyboardEvents() returns) to omega, alpha and gamma commands and
  gait / head-correction switches. No pybullet, no display: tests feed it dicts.
- KeyboardControl, the glue: an on_step hook for snake_sim.evaluation.episode.run_episode
  that polls the window's keyboard through the simulation's own client and commands
  gait_node's loop (snake_gait.loop.GaitLoop, the one the run ticks) as the nodes would:
  the values go in as a gait/command stream, as teleop_node publishes it (so gait_node's
  command rules and watchdog apply), and a mode key sets the gait parameter, as teleop_node
  asks gait_node to. It prints the live values when they change.

Keys (KEY_HELP): up / down arrows omega +- omega_step, left / right arrows gamma +-
gamma_step (left turns left, REP-103), + or ] / - or [ alpha +- alpha_step, space stops
(omega 0), c the next head-correction mode, g the next gait.
"""

from dataclasses import dataclass
import math
import sys
import typing

from snake_common.validation import in_range
from snake_common.validation import one_of
from snake_gait.teleop import Command
from snake_gait.teleop import GAITS
from snake_gait.teleop import HEAD_CORRECTION_MODES
from snake_gait.teleop import next_in_cycle

# PyBullet's key codes and state bits (pybullet.B3G_*_ARROW, KEY_WAS_TRIGGERED, ...), kept
# here so that the core needs no pybullet; test_keyboard.py checks them against pybullet.
B3G_LEFT_ARROW = 65295
B3G_RIGHT_ARROW = 65296
B3G_UP_ARROW = 65297
B3G_DOWN_ARROW = 65298
KEY_IS_DOWN = 1
KEY_WAS_TRIGGERED = 2
KEY_WAS_RELEASED = 4

# Key code -> action. Characters come as their code (ord); both cases for the letters.
KEY_ACTIONS = {
    B3G_UP_ARROW: 'omega_up',
    B3G_DOWN_ARROW: 'omega_down',
    B3G_LEFT_ARROW: 'gamma_left',
    B3G_RIGHT_ARROW: 'gamma_right',
    ord('+'): 'alpha_up',
    ord('='): 'alpha_up',       # the + key without shift on most layouts
    ord(']'): 'alpha_up',
    ord('-'): 'alpha_down',
    ord('['): 'alpha_down',
    ord(' '): 'stop',
    ord('c'): 'next_head_correction',
    ord('C'): 'next_head_correction',
    ord('g'): 'next_gait',
    ord('G'): 'next_gait',
}

KEY_HELP = """\
keyboard (click the PyBullet window first):
  up / down arrows   omega + / - {omega_step:g} rad/s (forward / slower, then backward)
  left / right       gamma + / - {gamma_step:.1f} deg (turn left / right)
  + or ] / - or [    alpha + / - {alpha_step:.1f} deg (joint amplitude)
  space              stop (omega 0)
  c                  next head correction mode ({corrections})
  g                  next gait ({gaits})"""


@dataclass(frozen=True)
class KeyboardParams:
    """
    Step sizes and limits of the keyboard control, validated on construction.

    omega_step_rad_s and omega_max_rad_s (|omega| stays within it), rad/s; gamma_step_rad and
    gamma_max_rad (|gamma| stays within it), rad; alpha_step_rad, alpha_min_rad and
    alpha_max_rad, rad. The cycles are the modes c and g step through.

    Raises ValueError naming the field, the value and the allowed range.
    """

    omega_step_rad_s: float = 0.25
    omega_max_rad_s: float = 2.0 * math.pi
    gamma_step_rad: float = math.radians(2.0)
    gamma_max_rad: float = math.radians(30.0)
    alpha_step_rad: float = math.radians(5.0)
    alpha_min_rad: float = 0.0
    alpha_max_rad: float = math.radians(60.0)
    head_correction_cycle: tuple = ('off', 'kinematic', 'tuned', 'feedback')
    gait_cycle: tuple = GAITS

    def __post_init__(self):
        in_range('omega_max_rad_s', self.omega_max_rad_s, 0.0, 6.0 * math.pi, low_open=True,
                 unit='rad/s')
        in_range('omega_step_rad_s', self.omega_step_rad_s, 0.0, self.omega_max_rad_s,
                 low_open=True, unit='rad/s')
        in_range('gamma_max_rad', self.gamma_max_rad, 0.0, math.pi / 2.0, low_open=True,
                 unit='rad')
        in_range('gamma_step_rad', self.gamma_step_rad, 0.0, self.gamma_max_rad,
                 low_open=True, unit='rad')
        in_range('alpha_min_rad', self.alpha_min_rad, 0.0, math.pi / 2.0, unit='rad')
        in_range('alpha_max_rad', self.alpha_max_rad, self.alpha_min_rad, math.pi / 2.0,
                 unit='rad')
        in_range('alpha_step_rad', self.alpha_step_rad, 0.0, math.pi / 2.0, low_open=True,
                 unit='rad')
        for name, allowed in (('head_correction_cycle', HEAD_CORRECTION_MODES),
                              ('gait_cycle', GAITS)):
            values = getattr(self, name)
            if isinstance(values, str) or not values:
                raise ValueError(f'{name} = {values!r} is not allowed: it must be a non-empty '
                                 'tuple of ' + ', '.join(allowed))
            for value in values:
                one_of(name, value, allowed)

    def help_text(self):
        """Return the key help, with this object's steps and cycles."""
        return KEY_HELP.format(omega_step=self.omega_step_rad_s,
                               gamma_step=math.degrees(self.gamma_step_rad),
                               alpha_step=math.degrees(self.alpha_step_rad),
                               corrections=', '.join(self.head_correction_cycle),
                               gaits=', '.join(self.gait_cycle))


@dataclass(frozen=True)
class KeyOutput:
    """
    What to do after a batch of key events.

    command: the new omega/alpha/gamma targets (None: no value key was pressed).
    cycle_gait / cycle_head_correction: how many times to step to the next mode.
    actions: the actions taken, in key-code order (for the print-out and tests).
    """

    command: typing.Optional[Command] = None
    cycle_gait: int = 0
    cycle_head_correction: int = 0
    actions: tuple = ()


def triggered(events):
    """Return the key codes in events (PyBullet's {code: state bits}) that were pressed."""
    return sorted(code for code, state in events.items() if state & KEY_WAS_TRIGGERED)


class KeyboardTeleop:
    """
    The keyboard state machine: omega, alpha and gamma targets changed step by step.

    A key acts once per press (on KEY_WAS_TRIGGERED): holding it does not repeat. Values
    are clamped to the KeyboardParams limits.
    """

    def __init__(self, params, omega=0.0, alpha=0.0, gamma=0.0):
        """Start from the given targets (rad/s, rad, rad), clamped to the limits."""
        self.params = params
        self.omega = _clamp(float(omega), -params.omega_max_rad_s, params.omega_max_rad_s)
        self.alpha = _clamp(float(alpha), params.alpha_min_rad, params.alpha_max_rad)
        self.gamma = _clamp(float(gamma), -params.gamma_max_rad, params.gamma_max_rad)

    def command(self):
        """Return the current targets as a Command."""
        return Command(self.omega, self.alpha, self.gamma)

    def on_keys(self, events):
        """
        Process one poll of key events ({key code: state bits}); returns a KeyOutput.

        Unknown keys and keys that were only held or released are ignored.
        """
        p = self.params
        actions = []
        gaits = corrections = 0
        values_changed = False
        for code in triggered(events):
            action = KEY_ACTIONS.get(code)
            if action is None:
                continue
            actions.append(action)
            if action == 'next_gait':
                gaits += 1
                continue
            if action == 'next_head_correction':
                corrections += 1
                continue
            values_changed = True
            if action == 'omega_up':
                self.omega = _step(self.omega, p.omega_step_rad_s, p.omega_max_rad_s)
            elif action == 'omega_down':
                self.omega = _step(self.omega, -p.omega_step_rad_s, p.omega_max_rad_s)
            elif action == 'gamma_left':
                self.gamma = _step(self.gamma, p.gamma_step_rad, p.gamma_max_rad)
            elif action == 'gamma_right':
                self.gamma = _step(self.gamma, -p.gamma_step_rad, p.gamma_max_rad)
            elif action == 'alpha_up':
                self.alpha = _clamp(self.alpha + p.alpha_step_rad, p.alpha_min_rad,
                                    p.alpha_max_rad)
            elif action == 'alpha_down':
                self.alpha = _clamp(self.alpha - p.alpha_step_rad, p.alpha_min_rad,
                                    p.alpha_max_rad)
            elif action == 'stop':
                self.omega = 0.0
        command = self.command() if values_changed else None
        return KeyOutput(command, gaits, corrections, tuple(actions))


def _clamp(value, low, high):
    return min(max(value, low), high)


def _step(value, step, limit):
    value = _clamp(value + step, -limit, limit)
    # Up then down must give exactly 0 (not 1e-17): the heading hold engages on gamma == 0.
    return 0.0 if abs(value) < 1e-6 * abs(step) else value


def format_state(command, gait, head_correction):
    """Return the one-line print-out of the live values."""
    return (f'omega {command.omega:+.2f} rad/s  alpha {math.degrees(command.alpha):.1f} deg  '
            f'gamma {math.degrees(command.gamma):+.1f} deg  gait {gait}  head correction '
            f'{head_correction}')


class KeyboardControl:
    """
    An on_step hook for run_episode: keyboard events of the PyBullet window -> gait_node's loop.

    loop: the snake_gait.loop.GaitLoop the run ticks (run_episode's gait_loop; see
    snake_sim.evaluation.episode.make_gait_loop). Polls the keyboard at poll_rate_hz of sim
    time (the window is paced to real time, so that is also wall time), starting from the
    loop's targets. At every poll the current values go to the loop as a gait/command
    message at that time (GaitLoop.gait_command), the stream teleop_node publishes; a mode
    key sets the loop's gait parameters (GaitLoop.set_params), as a parameter set on
    gait_node. poll: callable(sim) returning the events, by default
    sim.client.getKeyboardEvents() (the window's keyboard, through the simulation's own
    client). Writes the key help on the first call and a line with the live values whenever
    they change, to stream (stderr by default), and what gait_node would log about the
    commands. A mode the gait refuses (a ValueError from GaitParams) is reported and skipped.
    """

    def __init__(self, loop, params=None, poll_rate_hz=30.0, stream=None, poll=None):
        """Set up; nothing is polled or sent before the first call."""
        self.loop = loop
        self.params = params if params is not None else KeyboardParams()
        self.poll_period_s = 1.0 / in_range('poll_rate_hz', poll_rate_hz, 0.0, 1000.0,
                                            low_open=True, unit='Hz')
        self.stream = stream if stream is not None else sys.stderr
        self.poll = poll if poll is not None else _window_events
        self.core = None
        self._next_poll_s = 0.0

    def start(self):
        """Start from the loop's targets: write the key help and the values."""
        t = self.loop.gen.targets
        self.core = KeyboardTeleop(self.params, t['omega'], t['alpha'], t['gamma'])
        self._say(self.params.help_text())
        self._say(self._state())

    def __call__(self, sim, gait_output, generator):
        """Poll and apply the keyboard (run_episode's on_step signature)."""
        if self.core is None:
            from snake_sim.physics.bullet import pybullet
            # The window's own shortcuts (c: contact points, g: the GUI panels, w:
            # wireframe ...) would fire on our keys as well. Harmless in DIRECT mode.
            sim.client.configureDebugVisualizer(pybullet.COV_ENABLE_KEYBOARD_SHORTCUTS, 0)
            self.start()
        if sim.time_s + 1e-9 < self._next_poll_s:
            return
        # On a fixed grid: the gait's ticks (50 Hz in the pipeline) do not slow the polls.
        while self._next_poll_s <= sim.time_s + 1e-9:
            self._next_poll_s += self.poll_period_s
        self.apply(self.poll(sim), sim.time_s)

    def apply(self, events, now_s):
        """Apply one poll of key events at now_s (s, the node clock); returns the KeyOutput."""
        assert self.core is not None, 'apply() before start()'
        out = self.core.on_keys(events)
        changed = out.command is not None
        for field, count, cycle in (('gait', out.cycle_gait, self.params.gait_cycle),
                                    ('head_correction', out.cycle_head_correction,
                                     self.params.head_correction_cycle)):
            for _ in range(count):
                changed |= self._cycle(field, cycle)
        command = self.core.command()
        for line in self.loop.gait_command(list(Command.NAMES), list(command.values()),
                                           now_s):
            self._say(f'gait_node: {line.level}: {line.text}')
        if changed:
            self._say(self._state())
        return out

    def _state(self):
        assert self.core is not None, '_state() before start()'
        p = self.loop.params
        return format_state(self.core.command(), p.gait, p.head_correction)

    def _cycle(self, field, cycle):
        current = getattr(self.loop.params, field)
        target = next_in_cycle(current, cycle)
        try:
            self.loop.set_params(self.loop.params.replace(**{field: target}))
        except ValueError as e:
            self._say(f'keyboard: cannot switch {field} to {target}: {e}')
            return False
        return True

    def _say(self, text):
        self.stream.write(text + '\n')
        self.stream.flush()


def _window_events(sim):
    return sim.client.getKeyboardEvents()
