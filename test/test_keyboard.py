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
Keyboard control of snake-sim --gui: key events in PyBullet's format -> gait commands.

The window itself cannot be opened here (no display): the core gets synthetic event dicts
as BulletClient.getKeyboardEvents() returns them, and the glue runs in DIRECT mode with a
scripted event source in place of the window's keyboard.
"""

import io
import math

import numpy as np
import pybullet as p
import pytest

from snake_gait.params import GaitParams
from snake_sim.cli import keyboard
from snake_sim.cli.keyboard import KeyboardControl
from snake_sim.cli.keyboard import KeyboardParams
from snake_sim.cli.keyboard import KeyboardTeleop
from snake_sim.evaluation.episode import make_gait_loop

PRESS = p.KEY_WAS_TRIGGERED | p.KEY_IS_DOWN


def press(*keys):
    """Return the events of one poll in which keys (codes or characters) were pressed."""
    return {ord(k) if isinstance(k, str) else k: PRESS for k in keys}


def test_key_codes_are_pybullets():
    assert (keyboard.B3G_UP_ARROW, keyboard.B3G_DOWN_ARROW, keyboard.B3G_LEFT_ARROW,
            keyboard.B3G_RIGHT_ARROW) == (p.B3G_UP_ARROW, p.B3G_DOWN_ARROW, p.B3G_LEFT_ARROW,
                                          p.B3G_RIGHT_ARROW)
    assert (keyboard.KEY_IS_DOWN, keyboard.KEY_WAS_TRIGGERED, keyboard.KEY_WAS_RELEASED) == (
        p.KEY_IS_DOWN, p.KEY_WAS_TRIGGERED, p.KEY_WAS_RELEASED)


@pytest.mark.parametrize('events, omega, alpha_deg, gamma_deg', [
    ({p.B3G_UP_ARROW: p.KEY_WAS_TRIGGERED}, 1.25, 30.0, 0.0),
    ({p.B3G_DOWN_ARROW: PRESS}, 0.75, 30.0, 0.0),
    ({p.B3G_LEFT_ARROW: PRESS}, 1.0, 30.0, 2.0),          # left turns left: gamma > 0
    ({p.B3G_RIGHT_ARROW: PRESS}, 1.0, 30.0, -2.0),
    (press('+'), 1.0, 35.0, 0.0),
    (press('='), 1.0, 35.0, 0.0),
    (press(']'), 1.0, 35.0, 0.0),
    (press('-'), 1.0, 25.0, 0.0),
    (press('['), 1.0, 25.0, 0.0),
    (press(' '), 0.0, 30.0, 0.0),
    (press(p.B3G_UP_ARROW, p.B3G_LEFT_ARROW, '+'), 1.25, 35.0, 2.0),
])
def test_each_value_key_steps_its_value(events, omega, alpha_deg, gamma_deg):
    core = KeyboardTeleop(KeyboardParams(), omega=1.0, alpha=math.radians(30.0))
    out = core.on_keys(events)
    assert out.command.omega == pytest.approx(omega)
    assert math.degrees(out.command.alpha) == pytest.approx(alpha_deg)
    assert math.degrees(out.command.gamma) == pytest.approx(gamma_deg)
    assert (out.cycle_gait, out.cycle_head_correction) == (0, 0)


def test_held_released_and_unknown_keys_do_nothing():
    core = KeyboardTeleop(KeyboardParams(), omega=1.0)
    for events in ({p.B3G_UP_ARROW: p.KEY_IS_DOWN}, {p.B3G_UP_ARROW: p.KEY_WAS_RELEASED},
                   press('x', 'q', p.B3G_F1, p.B3G_SHIFT), {}):
        out = core.on_keys(events)
        assert out.command is None and out.actions == ()
    assert core.omega == 1.0


def test_values_stay_within_limits_and_come_back_to_exactly_zero():
    params = KeyboardParams()
    core = KeyboardTeleop(params)
    for _ in range(100):
        core.on_keys(press(p.B3G_UP_ARROW, p.B3G_LEFT_ARROW, '+'))
    assert core.omega == pytest.approx(params.omega_max_rad_s)
    assert core.gamma == pytest.approx(params.gamma_max_rad)
    assert core.alpha == pytest.approx(params.alpha_max_rad)
    for _ in range(200):
        core.on_keys(press(p.B3G_DOWN_ARROW, p.B3G_RIGHT_ARROW, '-'))
    assert core.omega == pytest.approx(-params.omega_max_rad_s)
    assert core.alpha == params.alpha_min_rad
    core = KeyboardTeleop(params)
    for keys in ([p.B3G_LEFT_ARROW] * 3 + [p.B3G_RIGHT_ARROW] * 3):
        core.on_keys(press(keys))
    assert core.gamma == 0.0          # exactly: the heading hold engages on gamma == 0


def test_mode_keys_ask_for_the_next_mode():
    core = KeyboardTeleop(KeyboardParams())
    out = core.on_keys(press('c', 'g'))
    assert out.command is None
    assert (out.cycle_gait, out.cycle_head_correction) == (1, 1)
    assert core.on_keys(press('C')).cycle_head_correction == 1


def test_keyboard_params_name_the_bad_field():
    with pytest.raises(ValueError, match='omega_step_rad_s = -1'):
        KeyboardParams(omega_step_rad_s=-1)
    with pytest.raises(ValueError, match='head_correction_cycle'):
        KeyboardParams(head_correction_cycle=('off', 'wobbly'))
    text = KeyboardParams().help_text()
    assert 'up / down arrows' in text and 'off, kinematic, tuned, feedback' in text


def test_control_commands_gait_nodes_loop_and_prints_changes():
    loop = make_gait_loop(GaitParams(omega=1.0))
    gen = loop.gen
    stream = io.StringIO()
    control = KeyboardControl(loop, stream=stream)
    control.core = KeyboardTeleop(control.params, **gen.targets)
    control.apply(press(p.B3G_UP_ARROW, p.B3G_LEFT_ARROW), 0.1)
    assert gen.targets['omega'] == pytest.approx(1.25)
    assert gen.targets['gamma'] == pytest.approx(math.radians(2.0))
    control.apply(press('c'), 0.2)
    assert loop.params.head_correction == 'kinematic'
    control.apply(press('c'), 0.3)
    assert loop.params.head_correction == 'tuned'
    control.apply(press('g'), 0.4)
    assert loop.params.gait == 'caterpillar'
    assert gen.targets['omega'] == pytest.approx(1.25)   # the stream keeps the key's values
    control.apply({}, 0.5)
    assert loop.watchdog.last_s == 0.5        # every poll is a gait/command, as teleop's
    lines = stream.getvalue().splitlines()
    assert len(lines) == 4                                 # one per change, none for {}
    assert lines[0].startswith('omega +1.25 rad/s  alpha 30.0 deg  gamma +2.0 deg')
    assert lines[-1].endswith('gait caterpillar  head correction tuned')


def test_gait_nodes_watchdog_stops_the_gait_when_the_keyboard_goes_quiet():
    # The keys go in through gait_node's command input, so its watchdog (0.5 s) applies:
    # polls stop (a frozen window), the gait ramps to a stop as on the robot.
    loop = make_gait_loop(GaitParams(omega=0.0), command_rate_hz=50.0, pipeline=True)
    control = KeyboardControl(loop, stream=io.StringIO())
    control.start()
    control.apply(press(p.B3G_UP_ARROW), 0.0)
    assert loop.gen.targets['omega'] == pytest.approx(0.25)
    assert not loop.tick(400_000_000).watchdog_stopped     # 0.4 s: still fed
    tick = loop.tick(600_000_000)                          # 0.6 s: quiet for 0.6 s
    assert tick.watchdog_stopped
    assert loop.gen.targets['omega'] == 0.0
    assert any('no gait/command or cmd_vel' in line.text for line in tick.log)


@pytest.mark.sim
@pytest.mark.parametrize('pipeline', [False, True], ids=['direct', 'pipeline'])
def test_keys_drive_the_simulated_snake_and_space_stops_it(pipeline):
    from snake_sim.evaluation.episode import run_episode
    from snake_sim.physics.params import SimParams
    # 8 presses of the up arrow, 0.1 s apart (one per poll): omega 8 x 0.25 = 2 rad/s.
    script = {0.5 + k * 0.1: press(p.B3G_UP_ARROW) for k in range(8)}
    script[3.0] = press(' ')
    polls = []

    def poll(sim):
        polls.append(sim.time_s)
        due = [t for t in script if t <= sim.time_s + 1e-9]
        events = {}
        for t in due:
            events.update(script.pop(t))
        return events

    stream = io.StringIO()
    gait = GaitParams(omega=0.0, alpha=math.radians(41.0), omega_accel_rad_s2=10.0,
                      alpha_rate_rad_s=2.0)
    sp = SimParams(objects=())
    loop = make_gait_loop(gait, sp, pipeline=pipeline)
    res = run_episode(gait, sp, 5.0, pipeline=pipeline, gait_loop=loop,
                      on_step=KeyboardControl(loop, stream=stream, poll=poll))
    s = res.series
    i = {t: int(np.searchsorted(s['t'], t)) for t in (0.5, 2.9, 4.0, 4.99)}
    assert s['omega'][i[2.9]] == pytest.approx(2.0)
    com = s['com_xy']
    assert com[i[2.9], 0] - com[i[0.5], 0] > 0.2             # forward
    assert np.hypot(*(com[i[4.99]] - com[i[4.0]])) < 0.005   # stopped
    assert 30 * 5.0 - 2 <= len(polls) <= 30 * 5.0 + 2        # polled at 30 Hz, not 240
    assert 'keyboard (click the PyBullet window first)' in stream.getvalue()


@pytest.mark.sim
def test_default_polling_goes_through_the_sims_own_client():
    # DIRECT mode: the same BulletClient calls as in the window, with no keys pressed.
    from snake_sim.evaluation.episode import run_episode
    from snake_sim.physics.params import SimParams
    stream = io.StringIO()
    gait = GaitParams(omega=1.0)
    loop = make_gait_loop(gait)
    control = KeyboardControl(loop, stream=stream)
    res = run_episode(gait, SimParams(objects=()), 0.3, on_step=control, gait_loop=loop)
    assert control.core is not None and control.core.omega == 1.0
    assert res.series['omega'][-1] > 0.0
    assert stream.getvalue().count('\n') == 8    # help (a title, 6 keys) and the start values
