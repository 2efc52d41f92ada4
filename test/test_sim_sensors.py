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

"""Sensors, the wheel force law and the metrics: camera, IMU, odometry, window, shifts."""

import math

import numpy as np
import pytest

from snake_common import quaternion
from snake_sim.evaluation import metrics
from snake_sim.physics import ground
from snake_sim.physics.params import SimParams
from snake_sim.physics.sim import camera_intrinsics, SnakeSim

pytestmark = pytest.mark.sim


def test_camera_frames_are_not_empty_and_shift_when_the_head_turns():
    params = SimParams(n_segments=3, objects=('cubes', 'cans'))
    with SnakeSim(params) as sim:
        sim.step(10)
        before = sim.render_camera()
        yaw0 = sim.head_yaw
        assert before.shape == (120, 160, 3) and before.dtype == np.uint8
        assert before.std() > 10.0
        # The cubes are in view: saturated colours, not only the grey floor and white sky.
        spread = before.max(axis=2).astype(int) - before.min(axis=2)
        assert (spread > 100).sum() > 20
        sim.set_joint_targets([0.12, 0.0], names=['joint_1_yaw', 'joint_2_yaw'])
        sim.step(120)
        after = sim.render_camera()
        turned = sim.head_yaw - yaw0
    assert turned > 0.03          # the head turned left ...
    shift = metrics.image_shifts([before, after])[0]
    fx = camera_intrinsics(160, 120, params.camera_hfov_rad)[0]
    # ... so the scene moved right in the image, by about fx * tan(turn) for far objects.
    assert shift == pytest.approx(fx * math.tan(turned), rel=0.3)
    assert metrics.image_shifts([before, before])[0] == pytest.approx(0.0, abs=0.05)


def test_camera_size_and_intrinsics_follow_the_parameters():
    params = SimParams(n_segments=2, camera_width_px=64, camera_height_px=48,
                       camera_hfov_rad=math.radians(90.0))
    with SnakeSim(params) as sim:
        assert sim.render_camera().shape == (48, 64, 3)
        fx, fy, cx, cy = sim.camera_intrinsics()
    assert fx == pytest.approx(32.0) and fy == fx
    assert (cx, cy) == (31.5, 23.5)


def test_imu_and_odometry_at_rest_and_turning():
    with SnakeSim(SimParams(n_segments=4)) as sim:
        sim.step(60)
        q, w, acc = sim.imu()
        assert acc == pytest.approx([0.0, 0.0, 9.81], abs=0.05)
        assert np.linalg.norm(w) < 1e-3
        assert sim.com_position[:2] == pytest.approx([-1.5 * 0.11, 0.0], abs=1e-3)
        assert sim.body_yaw == pytest.approx(0.0, abs=1e-4)
        sim.set_joint_targets([0.5], names=['joint_1_yaw'])
        rates = []
        for _ in range(60):
            sim.step()
            rates.append((sim.imu()[1][2], sim.head_yaw_rate))
        rates = np.array(rates)
        assert rates[:, 0].max() > 0.5               # the head turned left, measurably
        assert rates[:, 0] == pytest.approx(rates[:, 1], rel=1e-3, abs=1e-3)   # about level


def reference_wheel_forces(vel_xy, heading, load_n, lateral_damping, lateral_mu, rolling_mu,
                           rolling_v0):
    """
    Return the wheel law of snake_sim.physics.ground in numpy: (k, 2) forces, N, world frame.

    vel_xy: (k, 2) horizontal velocities of the segments' centres, m/s; heading: (k,) rad;
    load_n: (k,) or scalar wheel load, N (0 for a wheel off the ground); lateral_damping in
    N s/m; lateral_mu and rolling_mu dimensionless; rolling_v0 in m/s.
    """
    v = np.asarray(vel_xy, dtype=float)
    c = np.cos(heading)
    s = np.sin(heading)
    v_roll = v[:, 0] * c + v[:, 1] * s
    v_lat = -v[:, 0] * s + v[:, 1] * c
    cap = lateral_mu * np.asarray(load_n, dtype=float)
    f_lat = -np.clip(lateral_damping * v_lat, -cap, cap)
    f_roll = -rolling_mu * load_n * np.tanh(v_roll / rolling_v0)
    return np.stack([f_roll * c - f_lat * s, f_roll * s + f_lat * c], axis=1)


def reference_load_fade(height_above_rest_m, fade_m=0.005):
    """Return the fraction (0 to 1) of a wheel's load left at this lift above its rest height."""
    return np.clip(1.0 - np.asarray(height_above_rest_m, dtype=float) / fade_m, 0.0, 1.0)


@pytest.mark.parametrize('heading', [0.0, 0.5, math.pi / 4, 2.0, -2.5])
def test_wheel_forces_rotate_with_the_segment(heading):
    # The same velocity relative to the segment gives the same force relative to it.
    rel_v = np.array([[0.3, 0.05], [0.0, -0.2], [0.1, 0.0]])
    c, s = math.cos(heading), math.sin(heading)
    rot = np.array([[c, -s], [s, c]])
    f0 = reference_wheel_forces(rel_v, np.zeros(3), 2.0, 30.0, 1.0, 0.05, 0.01)
    f = reference_wheel_forces(rel_v @ rot.T, np.full(3, heading), 2.0, 30.0, 1.0, 0.05, 0.01)
    assert f == pytest.approx(f0 @ rot.T, abs=1e-12)
    # The law the simulation runs, on wheels at rest height, says the same.
    quats = [(0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))] * 3
    vel = [(vx, vy, 0.0) for vx, vy in rel_v @ rot.T]
    fl = ground.wheel_forces_list([(0.0, 0.0, 0.025)] * 3, quats, vel, 2.0, 0.025, 30.0, 1.0,
                                  0.05, 0.01)
    assert np.array([fi[:2] for fi in fl]) == pytest.approx(f, abs=1e-12)
    # Sideways: viscous 30 N s/m capped at mu * load = 2 N; along: rolling drag only.
    assert f0[0] == pytest.approx([-0.1 * math.tanh(30.0), -1.5])
    assert f0[1] == pytest.approx([0.0, 2.0])


def test_yaws_of_quaternions():
    yaw = np.array([0.0, 0.7, -2.0, 3.0])
    q = np.stack([np.zeros(4), np.zeros(4), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
    assert quaternion.yaws(q) == pytest.approx(yaw)


def test_steady_window_skips_the_ramp_and_keeps_whole_cycles():
    rate = 100.0
    t = np.arange(0, 10, 1 / rate)
    omega = np.minimum(t, 2.0) * math.pi           # ramps to 2 pi rad/s (1 s cycles) at 2 s
    phase = np.cumsum(omega) / rate
    alpha = np.full_like(t, 0.5)
    i0, i1, marks = metrics.steady_window(t, phase, omega, alpha, 2 * math.pi, 0.5,
                                          settle_cycles=1.0)
    assert t[i0] >= 3.0 and len(marks) >= 6
    cycles = np.diff(phase[marks]) / (2 * math.pi)
    assert cycles == pytest.approx(np.ones(len(marks) - 1), abs=0.02)
    # Not even one steady cycle: no window.
    _i0, _i1, marks = metrics.steady_window(t[:300], phase[:300], omega[:300],
                                            alpha[:300], 2 * math.pi, 0.5)
    assert len(marks) == 0


def test_lowpass_keeps_the_gait_and_removes_chatter():
    rate = 240.0
    t = np.arange(0, 8, 1 / rate)
    gait = np.sin(1.25 * math.pi * t)
    noisy = gait + 0.3 * np.sin(2 * math.pi * 60 * t)
    out = metrics.lowpass(noisy, rate)
    assert np.max(np.abs(out[240:-240] - gait[240:-240])) < 0.02


def test_fast_wheel_law_matches_the_reference():
    rng = np.random.default_rng(3)
    n = 12
    yaw = rng.uniform(-math.pi, math.pi, n)
    quats = np.stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
    vel = rng.normal(0.0, 0.3, (n, 3))
    z = np.full(n, 0.025)
    z[3] = 0.0275            # half lifted: half the load
    z[5] = 0.04              # off the ground: no force
    pos = np.stack([np.zeros(n), np.zeros(n), z], axis=1)
    args = (30.0, 0.8, 0.05, 0.01)
    fast = ground.wheel_forces_list(pos.tolist(), quats.tolist(), vel.tolist(), 2.0, 0.025,
                                    *args)
    load = 2.0 * reference_load_fade(z - 0.025)
    ref = reference_wheel_forces(vel[:, :2], yaw, load, *args)
    assert fast[5] is None
    got = np.array([f[:2] if f is not None else (0.0, 0.0) for f in fast])
    assert got == pytest.approx(ref, abs=1e-12)
