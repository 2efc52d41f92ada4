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
The head corrections on the simulated snake through the pipeline's loop, realistic profile.

Gait at 50 Hz on the sim clock, ideal servos (6 rad/s) following each command's velocity
(the ideal command path), head IMU at 100 Hz delivered 30 ms late with gyro noise
0.01 rad/s and bias 0.02 rad/s and no orientation (config/profiles/realistic.yaml, with
servo_profile ideal; test/pipeline_line.py).
Ratios are against off in the same loop and profile, over the last 10 s.
"""

import math

import numpy as np
from pipeline_line import heading_drift_deg_per_cycle, run_pipeline, window_figures
import pytest

from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.evaluation.metrics import lowpass
from snake_sim.physics.params import SimParams

pytestmark = pytest.mark.sim
OMEGA = 1.25 * math.pi


def gait(mode, n_segments=9, **kw):
    return GaitParams.from_winding(a=math.pi / 3, n_segments=n_segments, omega=OMEGA,
                                   head_correction=mode, **kw)


def realistic(**changes):
    # The realistic IMU with the ideal servo and command path: the figures these targets
    # were set for. With the profile's hobby servo, and through a board's chain, the
    # figures are bench/robot_path.py's (docs/robot_path.md; the LX-16A test below holds
    # a floor under one of them).
    changes.setdefault('servo_profile', 'ideal')
    return SimParams.profile('realistic', **changes)


def figures(mode, duration_s=30.0, sim=None, n_segments=9, **kw):
    sp = sim if sim is not None else realistic(n_segments=n_segments)
    res = run_pipeline(gait(mode, n_segments, **kw), sp, duration_s)
    return window_figures(res, duration_s - 10.5, duration_s - 0.5), res


@pytest.fixture(scope='module')
def off():
    return figures('off')[0]


def test_feedback_meets_the_targets_with_a_real_imu(off):
    on, res = figures('feedback')
    filtered, rms, raw = (o / f for o, f in zip(off, on))
    assert off[0] > 200.0                 # the uncorrected head swings at about 235 deg/s
    assert filtered >= 30.0 and rms >= 60.0 and raw >= 15.0
    assert [t for _, t in res['events'] if 'gyro bias estimated' in t]


def test_tuned_meets_its_target_at_50_hz(off):
    on, _ = figures('tuned')
    assert off[0] / on[0] >= 15.0


def test_feedback_is_stable_at_50_ms_and_deaf_to_a_constant_bias(off):
    late, _ = figures('feedback', sim=realistic(imu_latency_s=0.05))
    biased, _ = figures('feedback', sim=realistic(gyro_bias_rad_s=0.1))
    assert off[0] / late[0] >= 30.0
    assert off[0] / biased[0] >= 30.0


@pytest.mark.parametrize('mode', ['tuned', 'feedback'])
def test_a_long_straight_run_stays_steady_and_on_course(mode):
    res = run_pipeline(gait(mode), realistic(), 120.0)
    early = window_figures(res, 40.0, 60.0)[0]
    late = window_figures(res, 99.0, 119.0)[0]
    assert late <= 1.2 * early
    assert abs(heading_drift_deg_per_cycle(res, 30.0, 119.0, OMEGA)) <= 0.5


def test_a_ten_segment_snake_learns_on_top_of_the_kinematic_fallback():
    # No packaged table for 10 segments (there are for 7, 9 and 12).
    off10, _ = figures('off', n_segments=10)
    on10, res = figures('feedback', n_segments=10)
    assert off10[0] / on10[0] >= 10.0
    notes = [t for _, t in res['events'] if 'kinematic' in t]
    assert len(notes) == 1 and 'n_segments 10' in notes[0]


class _Miscalibrated:
    """Every yaw servo 0.6 deg off: the gait's targets plus an offset the gait cannot see."""

    def __init__(self, params):
        self.gen = GaitGenerator(params)
        self.offset = math.radians(0.6)

    def step(self, dt, sensors=None):
        out = self.gen.step(dt, sensors)
        pos = out.positions.copy()
        pos[:len(pos) // 2] += self.offset
        return out._replace(positions=pos)


def test_heading_hold_from_the_gyro_alone_keeps_a_miscalibrated_snake_straight():
    drift = {}
    for hold in (False, True):
        p = gait('tuned', heading_hold=hold)
        res = run_pipeline(p, realistic(), 40.0, generator=_Miscalibrated(p))
        drift[hold] = heading_drift_deg_per_cycle(res, 20.0, 39.0, OMEGA)
    assert abs(drift[False]) > 2.0
    assert abs(drift[True]) <= 0.5


def test_feedback_with_heading_hold_stays_flat_with_a_perfect_imu():
    """
    Keep still over 90 s: the old P-loop feedback and the heading hold did not.

    They grew a heading oscillation after 25-30 s (per-10-s peaks 1.6, 2.2, 3.4, 20.5,
    26.6 deg/s). The learned feedback has no term at k = 0, so it cannot steer, and the two
    loops no longer fight on the slow heading.
    """
    res = run_episode(gait('feedback'), duration_s=90.0)
    t = res.series['t']
    rate = lowpass(np.degrees(res.series['head_yaw_rate']), res.sim_params.physics_rate_hz)
    peaks = [np.max(np.abs(rate[(t >= a) & (t < a + 10.0)])) for a in range(20, 90, 10)]
    assert max(peaks[1:]) <= 1.3 * peaks[0] + 0.2
    assert max(peaks) < 3.0


@pytest.mark.sim
def test_feedback_holds_through_the_lx16a_chain():
    # The robot's path in process (bench/robot_path.py's lx16a rows): gait_node's loop, the
    # driver's chain and link on the simulation's clock, the bus board and the LX-16A servo
    # model (resolution, deadband, backlash), at the worst of its ten frame phases (4 ms
    # with the realistic IMU's gyro filter; 8 ms before it): docs/robot_path.md gives off
    # 237.1, feedback 11.0 deg/s there, RMS 3.3.
    from snake_sim.evaluation.pipeline import PipelineRun, run_in_process
    figures = {}
    for mode in ('off', 'feedback'):
        run = PipelineRun(mode=mode, profile='realistic', warmup_s=20.0, measure_s=8.0,
                          sim_overrides=(('actuation', 'lx16a'), ('actuation_phase_s', 0.004),
                                         ('actuation_baud', 115200), ('servo_profile', 'lx16a'),
                                         ('actuation_pulse_phase_s', 0.0)))
        figures[mode] = run_in_process(run)['head_yaw_rate_deg_s']
    off, fb = figures['off'], figures['feedback']
    assert off['peak'] > 220.0
    assert off['peak'] / fb['peak'] >= 15.0, (off['peak'], fb['peak'])
    assert off['rms'] / fb['rms'] >= 35.0, (off['rms'], fb['rms'])
