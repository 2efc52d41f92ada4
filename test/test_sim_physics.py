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
Physical sanity of the simulated snake (PyBullet DIRECT, short episodes, no camera).

The thesis gait (a = pi/3, Kn = 1, n = 9) on wheels: uncorrected peak head yaw rate is
a * omega, the snake makes about 0.7 body lengths per cycle, omega = 0 does not move it,
gamma > 0 turns it left, the kinematic correction cuts the peak head yaw rate at least 5x,
the results do not depend on the start heading, and a run repeats bit for bit.
"""

import functools
import math

import numpy as np
import pytest

from snake_common import quaternion
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.params import SimParams
from snake_sim.physics.sim import SnakeSim

pytestmark = pytest.mark.sim
A = math.pi / 3.0
FAST = 1.25 * math.pi    # the prototype's nominal speed: a 1.6 s cycle
SLOW = 0.5 * math.pi     # a 4 s cycle


def thesis_gait(omega, correction='off', **kw):
    # Quick ramps (the defaults take about 2 s) keep the episodes short.
    kw.setdefault('omega_accel_rad_s2', 10.0)
    kw.setdefault('alpha_rate_rad_s', 2.0)
    return GaitParams.from_winding(A, kn=1.0, omega=omega, head_correction=correction, **kw)


@functools.lru_cache(maxsize=None)
def episode(omega, correction='off', heading_deg=0.0, duration_s=6.0, gamma=0.0,
            settle_cycles=1.0):
    sim = SimParams(start_heading_rad=math.radians(heading_deg))
    return run_episode(thesis_gait(omega, correction, gamma=gamma), sim, duration_s,
                       settle_cycles=settle_cycles)


def peak(res):
    return res.metrics['head_yaw_rate_deg_s']['peak']


@pytest.mark.parametrize('omega, duration_s, settle', [(FAST, 6.0, 1.0), (SLOW, 9.0, 0.5)])
def test_uncorrected_peak_head_yaw_rate_is_a_omega(omega, duration_s, settle):
    res = episode(omega, duration_s=duration_s, settle_cycles=settle)
    assert res.metrics['window']['cycles'] >= 1
    assert peak(res) == pytest.approx(math.degrees(A * omega), rel=0.05)
    # A sinusoid: RMS = peak / sqrt(2).
    assert res.metrics['head_yaw_rate_deg_s']['rms'] == pytest.approx(
        peak(res) / math.sqrt(2.0), rel=0.05)


def test_wheels_give_about_0_7_body_lengths_per_cycle():
    m = episode(FAST).metrics
    assert m['body_lengths_per_cycle'] == pytest.approx(0.7, rel=0.2)
    assert m['speed_m_s'] == pytest.approx(
        m['body_lengths_per_cycle'] * 0.99 / (2 * math.pi / FAST), rel=0.01)
    assert abs(m['heading_drift_deg_per_cycle']) < 0.5   # a straight gait goes straight


def test_kinematic_correction_cuts_peak_head_yaw_rate_5x():
    off, corrected = episode(FAST), episode(FAST, 'kinematic')
    assert peak(off) / peak(corrected) >= 5.0
    # ... without costing much speed.
    assert corrected.metrics['speed_m_s'] > 0.9 * off.metrics['speed_m_s']


def test_omega_zero_gives_no_motion():
    gait = GaitParams.from_winding(A, omega=0.0, alpha_rate_rad_s=2.0)
    res = run_episode(gait, SimParams(), 3.0)
    com = res.series['com_xy']
    i0 = int(np.searchsorted(res.series['t'], 1.5))    # the body has taken its shape
    assert np.hypot(*(com[-1] - com[i0])) < 1e-3
    assert res.metrics['speed_m_s'] < 1e-3
    assert np.all(np.abs(res.series['head_yaw_rate'][i0:]) < math.radians(1.0))


def test_positive_gamma_turns_left():
    left = episode(FAST, gamma=0.1).metrics['heading_drift_deg_per_cycle']
    right = episode(FAST, gamma=-0.1).metrics['heading_drift_deg_per_cycle']
    assert left > 3.0     # counter-clockwise seen from above (REP-103)
    assert right == pytest.approx(-left, rel=0.05)


@pytest.mark.parametrize('heading_deg', [30.0, 45.0, 90.0])
def test_results_do_not_depend_on_start_heading(heading_deg):
    ref = episode(FAST, 'kinematic').metrics
    got = episode(FAST, 'kinematic', heading_deg).metrics
    for key in ('speed_m_s', 'body_lengths_per_cycle'):
        assert got[key] == pytest.approx(ref[key], rel=0.05), key
    for key in ('head_yaw_rate_deg_s', 'camera_yaw_vs_travel_deg'):
        for stat in ('peak', 'rms'):
            assert got[key][stat] == pytest.approx(ref[key][stat], rel=0.05), (key, stat)
    assert got['heading_drift_deg_per_cycle'] == pytest.approx(
        ref['heading_drift_deg_per_cycle'], abs=0.5)
    # The path is the reference path, rotated by the heading.
    res, base = episode(FAST, 'kinematic', heading_deg), episode(FAST, 'kinematic')
    c, s = math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))
    rotated = base.series['com_xy'] @ np.array([[c, s], [-s, c]])
    assert np.max(np.abs(res.series['com_xy'] - rotated)) < 0.01


def test_same_inputs_same_trajectory_bit_for_bit():
    gait = thesis_gait(FAST, 'kinematic')
    a = run_episode(gait, SimParams(), 1.5)
    b = run_episode(gait, SimParams(), 1.5)
    for key in ('head_xyz', 'head_quat', 'joint_positions', 'com_xy'):
        assert np.array_equal(a.series[key], b.series[key]), key


def test_joint_signs_follow_the_convention():
    # Positive yaw: the front (head) turns left of the segment behind; positive pitch:
    # the front tips down (snake_common.joints).
    with SnakeSim(SimParams(n_segments=3)) as sim:
        sim.set_joint_targets([0.4, 0.0], names=['joint_1_yaw', 'joint_2_yaw'])
        sim.set_joint_targets([0.3], names=['joint_1_pitch'])
        sim.step(240)
        r1 = quaternion.matrix(sim.segment_quaternions[0])
        r2 = quaternion.matrix(sim.segment_quaternions[1])
        rel = r2.T @ r1
        assert math.atan2(rel[1, 0], rel[0, 0]) == pytest.approx(0.4, abs=0.02)
        assert math.atan2(-rel[2, 0], rel[0, 0]) == pytest.approx(0.3, abs=0.03)
        assert sim.joint_positions[0] == pytest.approx(0.4, abs=0.02)


def test_servo_speed_limit_and_joint_limit():
    with SnakeSim(SimParams(n_segments=3, servo_max_speed_rad_s=2.0)) as sim:
        sim.set_joint_targets([3.0], names=['joint_1_yaw'])    # clamped to +90 deg
        assert sim.joint_targets[0] == pytest.approx(math.pi / 2.0)
        sim.step(24)
        speed = abs(sim.joint_velocities[0])
        assert speed == pytest.approx(2.0, rel=0.05)
        with pytest.raises(ValueError, match='finite'):
            sim.set_joint_targets([math.nan], names=['joint_1_yaw'])
        with pytest.raises(ValueError, match='unknown'):
            sim.set_joint_targets([0.0], names=['joint_7_yaw'])


def test_isotropic_ground_runs_and_slips():
    # Without wheels the same gait slides sideways and makes far less headway.
    gait = thesis_gait(FAST)
    res = run_episode(gait, SimParams(ground='isotropic'), 6.0)
    wheels = episode(FAST)
    assert math.isfinite(res.metrics['speed_m_s'])
    assert res.metrics['body_lengths_per_cycle'] < 0.5 * wheels.metrics['body_lengths_per_cycle']
