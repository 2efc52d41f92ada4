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

"""The head IMU and servo model (snake_sim.physics.sensors, SimParams) against definitions."""

import math

import numpy as np
import pytest

from snake_common import quaternion
from snake_driver.actuation import ActuationChain
from snake_sim.physics.params import SimParams
from snake_sim.physics.sensors import ABSENT_COVARIANCE, ImuModel
from snake_sim.physics.sim import SnakeSim

RATE = 240.0
DT = 1.0 / RATE


def feed(params, truth_z, duration_s, quat=(0.0, 0.0, 0.0, 1.0)):
    """Run an ImuModel on a gyro z truth(t) stream at 240 Hz; return the samples delivered."""
    model = ImuModel(params)
    out = []
    for i in range(1, int(round(duration_s * RATE)) + 1):
        t = i * DT

        def read():
            return quat, (0.0, 0.0, truth_z(t)), (0.0, 0.0, 9.81)
        out += [(t, s) for s in model.update(t, read)]
    return model, out


def test_the_defaults_are_the_exact_sensor_delivered_at_once():
    model, got = feed(SimParams(), lambda t: math.sin(3.0 * t), 2.0)
    assert all(t == s.t_s == s.delivery_s for t, s in got)
    assert all(s.angular_velocity[2] == math.sin(3.0 * s.t_s) for _, s in got)
    assert all(s.orientation == (0.0, 0.0, 0.0, 1.0) for _, s in got)
    assert model.angular_velocity_covariance(5.0) == (0.0,) * 9
    assert model.orientation_covariance(5.0) == (0.0,) * 9


@pytest.mark.parametrize('rate_hz', [50.0, 100.0, 200.0, 240.0])
def test_the_rate_shows_in_the_sample_count(rate_hz):
    _, got = feed(SimParams(imu_rate_hz=rate_hz), lambda t: 0.0, 10.0)
    assert len(got) == pytest.approx(10.0 * rate_hz, rel=0.01)


def test_the_bias_shows_in_the_mean_and_the_noise_in_the_std():
    sp = SimParams(gyro_bias_rad_s=0.02, gyro_noise_rad_s=0.01, sensor_seed=3)
    _, got = feed(sp, lambda t: 0.5, 40.0)
    err = np.array([s.angular_velocity[2] for _, s in got]) - 0.5
    n = err.size
    assert n == pytest.approx(4000, abs=2)
    assert np.mean(err) == pytest.approx(0.02, abs=4 * 0.01 / math.sqrt(n))
    assert np.std(err) == pytest.approx(0.01, rel=0.05)
    # White: neighbouring samples are uncorrelated.
    assert abs(np.corrcoef(err[:-1], err[1:])[0, 1]) < 0.1
    # Another seed, other noise; the same seed, the same samples.
    _, again = feed(sp, lambda t: 0.5, 1.0)
    _, other = feed(sp.replace(sensor_seed=4), lambda t: 0.5, 1.0)
    first = [s.angular_velocity for _, s in got[:len(again)]]
    assert first == [s.angular_velocity for _, s in again]
    assert first != [s.angular_velocity for _, s in other]


def test_the_bias_random_walk_grows_as_sqrt_time():
    walk = 0.01
    finals = []
    for seed in range(200):
        _, got = feed(SimParams(gyro_bias_walk_rad_s_per_sqrt_s=walk, imu_rate_hz=20.0,
                                sensor_seed=seed), lambda t: 0.0, 4.0)
        finals.append(got[-1][1].angular_velocity[2])
    # After T = 4 s the bias has the std walk * sqrt(T) = 0.02 rad/s (200 walks: +-15 %).
    assert np.std(finals) == pytest.approx(walk * 2.0, rel=0.15)
    assert abs(np.mean(finals)) < 4 * walk * 2.0 / math.sqrt(200)


def test_the_latency_shows_in_the_cross_correlation_with_the_truth():
    latency = 0.03
    rng = np.random.default_rng(0)
    # A band-limited random truth: a sum of sines up to 20 Hz.
    freqs = rng.uniform(0.2, 20.0, 30)
    phases = rng.uniform(0.0, 2 * math.pi, 30)

    def truth(t):
        return float(np.sum(np.sin(2 * math.pi * freqs * t + phases)))

    _, got = feed(SimParams(imu_rate_hz=RATE, imu_latency_s=latency), truth, 20.0)
    # What a listener holds at each physics step: the newest sample delivered so far.
    t_grid = np.arange(1, int(20.0 * RATE) + 1) * DT
    held = np.zeros_like(t_grid)
    j = 0
    last = 0.0
    for i, t in enumerate(t_grid):
        while j < len(got) and got[j][0] <= t + 1e-9:
            last = got[j][1].angular_velocity[2]
            j += 1
        held[i] = last
    ref = np.array([truth(t) for t in t_grid])
    lags = np.arange(0, 30)
    xc = [np.dot(held[k:], ref[:ref.size - k]) for k in lags]
    lag_s = lags[int(np.argmax(xc))] * DT
    # Delivered at the first physics step at or after t + latency: within one step of it.
    assert latency - 1e-9 <= lag_s <= latency + DT + 1e-9
    assert all(s.delivery_s == pytest.approx(s.t_s + latency) for _, s in got)
    assert all(t >= s.delivery_s - 1e-9 and t - s.delivery_s < DT for t, s in got)


def test_absent_orientation_gives_no_quaternion_and_covariance_minus_one():
    model, got = feed(SimParams(imu_orientation='absent'), lambda t: 0.3, 1.0)
    assert all(s.orientation is None for _, s in got)
    assert model.orientation_covariance(1.0) == ABSENT_COVARIANCE
    assert model.orientation_covariance(1.0)[0] == -1.0


def test_integrated_orientation_drifts_with_the_bias():
    sp = SimParams(imu_orientation='integrated', gyro_bias_rad_s=0.02)
    model, got = feed(sp, lambda t: 0.0, 10.0)
    # The true yaw stays 0: the reported one is the integral of the bias, 0.02 rad/s x t.
    t, s = got[-1]
    assert quaternion.yaw(*s.orientation) == pytest.approx(0.02 * s.t_s, rel=1e-3)
    assert np.linalg.norm(s.orientation) == pytest.approx(1.0)
    cov = model.orientation_covariance(10.0)
    assert cov[8] == pytest.approx((0.02 * 10.0) ** 2) and cov[0] == 0.0
    cov_w = model.angular_velocity_covariance(10.0)
    assert cov_w[0] == cov_w[4] == cov_w[8] == pytest.approx(0.02 ** 2)


def test_the_sensor_fields_are_validated_with_their_names():
    for field, bad in (('imu_rate_hz', 0.0), ('imu_rate_hz', 1000.0), ('imu_latency_s', -0.1),
                       ('gyro_noise_rad_s', -1.0), ('servo_deadband_rad', 1.0),
                       ('imu_bandwidth_hz', -1.0), ('imu_bandwidth_hz', 120.0),
                       ('imu_orientation', 'magnetic'), ('sensor_seed', -1)):
        with pytest.raises(ValueError, match=field):
            SimParams(**{field: bad})


def test_the_realistic_profile_is_the_issue_s():
    sp = SimParams.profile('realistic')
    got = (sp.imu_rate_hz, sp.imu_latency_s, sp.gyro_noise_rad_s, sp.gyro_bias_rad_s,
           sp.imu_orientation, sp.servo_max_speed_rad_s, sp.imu_bandwidth_hz)
    assert got == (100.0, 0.03, 0.01, 0.02, 'absent', 6.0, 42.0)
    assert SimParams.profile('ideal') == SimParams()
    with pytest.raises(FileNotFoundError):
        SimParams.profile('no_such_profile')


def _amplitude(samples, hz):
    t = np.array([s.t_s for _, s in samples])
    z = np.array([s.angular_velocity[2] for _, s in samples])
    keep = t > 0.5                             # past any start-up
    t, z = t[keep], z[keep]
    basis = np.column_stack([np.sin(2 * math.pi * hz * t), np.cos(2 * math.pi * hz * t),
                             np.ones_like(t)])
    coef = np.linalg.lstsq(basis, z, rcond=None)[0]
    return math.hypot(coef[0], coef[1]), coef[2]


def test_the_gyro_filter_keeps_the_gait_and_takes_the_servo_staircase_out():
    # The MPU-6050's DLPF_CFG = 3 (42 Hz): a second-order Butterworth at the physics rate.
    # A steady rate passes as it is, from the first sample (no start-up transient); the
    # gait's fundamental (0.625 Hz) passes whole, the 50 Hz of a PWM board's pulses is cut
    # to |H(50 Hz)| = 1 / sqrt(1 + (50 / 42)^4) (0.58; at the physics rate, pre-warped),
    # and a rate at 110 Hz, which 100 Hz samples would fold to 10 Hz, to a tenth.
    sp = SimParams(imu_bandwidth_hz=42.0)
    _, got = feed(sp, lambda t: 0.3, 1.0)
    assert all(s.angular_velocity[2] == pytest.approx(0.3, abs=1e-12) for _, s in got)
    for hz, gain, tol in ((0.625, 1.0, 0.002), (50.0, 1.0 / math.sqrt(1 + (50 / 42) ** 4), 0.05),
                          (110.0, 0.0, 0.1)):
        _, got = feed(SimParams(imu_rate_hz=240.0, imu_bandwidth_hz=42.0),
                      lambda t: 0.2 + math.sin(2 * math.pi * hz * t), 6.0)
        amp, mean = _amplitude(got, hz)
        assert amp == pytest.approx(gain, abs=tol), hz
        assert mean == pytest.approx(0.2, abs=1e-3)
    # Off (the default), every sample is the exact rate at its step.
    _, got = feed(SimParams(), lambda t: math.sin(2 * math.pi * 50.0 * t), 1.0)
    assert all(s.angular_velocity[2] == math.sin(2 * math.pi * 50.0 * s.t_s) for _, s in got)


def test_the_follower_extrapolates_then_holds():
    f = ActuationChain(2, 0.05)
    assert not f.active
    f.command(1.0, [0.1, 0.2], [1.0, -2.0])
    pos, vel = f.targets(1.02)
    assert pos == pytest.approx([0.12, 0.16]) and vel == pytest.approx([1.0, -2.0])
    pos, vel = f.targets(1.5)
    assert pos == pytest.approx([0.15, 0.1]) and vel == pytest.approx([0.0, 0.0])
    f.command(2.0, [0.3], None, index=[1])
    pos, _ = f.targets(2.01)
    assert pos == pytest.approx([0.15, 0.3])
    f.hold([0.0, 0.5])
    assert f.targets(3.0)[0] == pytest.approx([0.0, 0.5]) and not f.active


def test_the_follower_starts_from_the_commands_own_time_not_its_arrival():
    # A 50 Hz command for t = 0.020 s is taken at the physics step before (240 Hz: 0.01667 s)
    # or arrives late (0.025 s): either way the target is where the gait meant it to be then.
    f = ActuationChain(1, 0.05)
    f.command(0.020, [0.5], [2.0])
    assert f.targets(0.0166667)[0] == pytest.approx([0.5 - 2.0 * 0.0033333], abs=1e-6)
    assert f.targets(0.025)[0] == pytest.approx([0.51])
    # Backwards no further than the extrapolation time.
    assert f.targets(-1.0)[0] == pytest.approx([0.5 - 2.0 * 0.05])


@pytest.mark.sim
def test_the_servo_ignores_target_changes_inside_its_deadband():
    names = ['joint_1_yaw']
    with SnakeSim(SimParams(n_segments=3, servo_deadband_rad=0.05)) as sim:
        sim.set_joint_targets([0.03], names=names)
        sim.step(120)
        assert abs(sim.joint_positions[0]) < 0.005
        # Small steps add up: once the target is 0.05 from what the servo holds, it moves,
        # and then holds that until the target leaves the band around it.
        for target in (0.04, 0.05):
            sim.set_joint_targets([target], names=names)
            sim.step(60)
        assert sim.joint_positions[0] == pytest.approx(0.05, abs=0.005)
        sim.set_joint_targets([0.06], names=names)
        sim.step(60)
        assert sim.joint_positions[0] == pytest.approx(0.05, abs=0.005)
    with SnakeSim(SimParams(n_segments=3)) as sim:
        sim.set_joint_targets([0.03], names=names)
        sim.step(120)
        assert sim.joint_positions[0] == pytest.approx(0.03, abs=0.005)
