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
The hobby servo model (snake_sim.physics.servo_model) driving PyBullet joints (DIRECT).

A three-segment snake on the ground; one yaw joint is commanded and watched. Every run is
deterministic (PyBullet DIRECT, fixed step, no noise).
"""

import dataclasses
import math

import numpy as np
import pytest

from snake_sim.physics.params import SimParams
from snake_sim.physics.servo_model import PROFILES, ServoBank
from snake_sim.physics.sim import SnakeSim

J = 0                     # joint_1_yaw


def make(servo=None, **kw):
    kw.setdefault('n_segments', 3)
    return SnakeSim(SimParams(**kw), servo=servo)


def settle(sim, target, steps=240):
    tg = np.zeros(len(sim.joint_names))
    tg[J] = target
    sim.set_joint_targets(tg)
    sim.step(steps)
    return sim.joint_positions[J]


def test_an_unknown_profile_is_refused_by_name():
    with pytest.raises(ValueError, match='servo_profile'):
        SimParams(servo_profile='hs999')


def test_deadband_holds_a_small_change_and_follows_a_large_one():
    prof = PROFILES['hs422']
    db = prof.deadband_rad
    with make(servo=prof) as sim:
        settle(sim, 0.3)
        here, servo = sim.joint_positions[J], sim.servo_positions[J]
        # Within the band of where the servo is: nothing moves.
        assert settle(sim, servo + 0.4 * db) == pytest.approx(here, abs=1e-6)
        assert settle(sim, servo - 0.4 * db) == pytest.approx(here, abs=1e-6)
        # Twice the band: it moves, and stops within half a band of the target.
        moved = settle(sim, servo + 2.0 * db)
        assert moved - here > db
        assert abs(sim.servo_positions[J] - (servo + 2.0 * db)) <= db / 2.0 + 1e-9


def test_resolution_quantises_the_target():
    prof = PROFILES['lx16a']
    step = prof.resolution_rad
    results = {}
    for frac in (0.4, 0.6, 1.4):
        with make(servo=prof) as sim:
            settle(sim, frac * step, 480)
            results[frac] = round(sim.servo_positions[J] / step)
    # 0.4 of a step is step 0 (nothing to do); 0.6 and 1.4 are both step 1.
    assert results == {0.4: 0, 0.6: 1, 1.4: 1}


def hysteresis(prof, amplitude=0.2, rate=0.1):
    """Return the joint's lag behind the command, rising minus falling, rad (slow sweep)."""
    with make(servo=prof, ground='isotropic', ground_friction=1.0) as sim:
        settle(sim, -amplitude, 480)
        dt = sim.params.dt_s
        n = int(2 * amplitude / rate / dt)
        lags = []
        for sweep in (1, -1):
            lag = []
            for k in range(n):
                cmd = sweep * (-amplitude + 2 * amplitude * (k + 1) / n)
                tg = np.zeros(len(sim.joint_names))
                tg[J] = cmd
                sim.set_joint_targets(tg)
                sim.step()
                if n // 4 <= k < 3 * n // 4:      # the middle half: past the reversal
                    lag.append(cmd - sim.joint_positions[J])
            lags.append(float(np.mean(lag)))
        return lags[0] - lags[1]


def test_backlash_shows_as_the_hysteresis_of_a_slow_reversal():
    prof = PROFILES['hs422']
    tight = dataclasses.replace(prof, backlash_rad=0.0)
    with_play, without = hysteresis(prof), hysteresis(tight)
    # The play adds itself to the width of the loop's own hysteresis (deadband and lag).
    assert with_play - without == pytest.approx(prof.backlash_rad, rel=0.3)
    assert without > 0.0


def top_speed(prof, load_n_m):
    """Return the joint's steady speed on a 1.2 rad step against a constant load, rad/s."""
    import pybullet
    with make(servo=prof, ground='isotropic', ground_friction=0.0) as sim:
        child = sim._joint_idx[J]       # the yaw joint's own link
        parent = -1                     # the head
        tg = np.zeros(len(sim.joint_names))
        tg[J] = 1.2
        sim.set_joint_targets(tg)
        speeds = []
        for _ in range(40):
            # The load acts between the joint's two links (it turns the snake as a whole
            # neither way), against the joint's motion once it moves (the yaw axis is -z).
            w = sim.joint_velocities[J]
            t = load_n_m * (1.0 if w > 0.05 else 0.0)
            sim.client.applyExternalTorque(sim.body, child, (0.0, 0.0, t), pybullet.WORLD_FRAME)
            sim.client.applyExternalTorque(sim.body, parent, (0.0, 0.0, -t),
                                           pybullet.WORLD_FRAME)
            sim.step()
            speeds.append(abs(sim.joint_velocities[J]))
        return float(np.median(speeds[20:]))     # past the start, before the end


def test_speed_drops_with_load_along_the_torque_speed_line():
    prof = PROFILES['lx16a']
    w0, stall = prof.no_load_speed_rad_s, prof.stall_torque_n_m
    free = top_speed(prof, 0.0)
    # Half the stall torque as a load: the line gives half the no-load speed.
    loaded = top_speed(prof, stall / 2.0)
    assert free == pytest.approx(w0, rel=0.05)
    assert loaded == pytest.approx(w0 / 2.0, rel=0.15)


def test_a_servo_without_pulses_goes_limp():
    bank = ServoBank(PROFILES['lx16a'], 2)
    pos, vel, force = bank.command([math.nan, 0.5], [0.1, 0.0], [0.0, 0.0], 1 / 240)
    assert force[0] == PROFILES['lx16a'].gear_friction_n_m and vel[0] == 0.0
    assert pos[0] == 0.1                       # it stays where it is, held by friction only
    assert vel[1] > 0.0


def test_the_ideal_profile_is_the_position_motor_of_before():
    with make() as a, make(servo_profile='ideal') as b:
        assert settle(a, 0.3) == settle(b, 0.3)
        assert a.servo_positions[J] == a.joint_positions[J]
