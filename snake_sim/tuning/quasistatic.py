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
A fast quasi-static model of the wheeled snake (numpy only, no pybullet).

The joints follow their targets exactly and the body has no inertia; each segment's wheels
resist motion with viscous forces, small along the segment (rolling, c_t) and large across it
(lateral slip, c_n). At every instant the forces and torques on the whole body balance, which
fixes the head's velocity (3 unknowns, a 3x3 linear system). A large c_n / c_t is the ideal
no-slip wheel; a finite ratio lets the wheels slip sideways the way a real robot does.

It runs a few hundred times faster than the PyBullet model, so it serves as an oracle in tests
and as a seed for the tuner (snake_sim.tuning.tune); it knows nothing of servo lag or dynamics.
"""

import dataclasses
import math

import numpy as np

from snake_common.validation import in_range


@dataclasses.dataclass(frozen=True)
class QuasiStaticParams:
    """Geometry and wheel drag of the quasi-static model (m, N s/m, N m s)."""

    n_segments: int = 9
    link_length_m: float = 0.11
    drag_along: float = 1.0       # c_t, rolling drag along the segment
    drag_across: float = 100.0    # c_n, lateral (slip) drag across the segment
    drag_turn: float = 0.0        # c_r, drag against each segment's rotation
    head_drag_across: float = -1.0  # the head's c_n; < 0 = drag_across (0.0 = a free head)

    def __post_init__(self):
        in_range('link_length_m', self.link_length_m, 0.0, 10.0, low_open=True, unit='m')
        in_range('drag_along', self.drag_along, 0.0, 1e9, low_open=True)
        in_range('drag_across', self.drag_across, 0.0, 1e9, low_open=True)
        in_range('drag_turn', self.drag_turn, 0.0, 1e9)
        in_range('head_drag_across', self.head_drag_across, -1.0, 1e9)


class QuasiStaticSnake:
    """
    The body's pose from prescribed joint angles: step(yaw_angles, yaw_rates, dt).

    Joint angles follow snake_common.joints' convention (front relative to rear), so link
    k + 1's yaw is theta_k - phi_k. The head is link 1; pose is its centre and yaw.
    """

    def __init__(self, params=None, x=0.0, y=0.0, yaw=0.0):
        """Place the head's centre at (x, y) m facing yaw rad."""
        self.p = params if params is not None else QuasiStaticParams()
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.yaw_rate = 0.0
        self.velocity = np.zeros(2)

    def link_poses(self, yaw_angles):
        """Return (centres (n, 2), yaws (n,)) of all links for the joint angles given."""
        q = np.asarray(yaw_angles, dtype=float)
        theta = self.yaw - np.concatenate(([0.0], np.cumsum(q)))
        t = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        half = 0.5 * self.p.link_length_m
        steps = -half * (t[:-1] + t[1:])
        centres = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]) + [self.x, self.y]
        return centres, theta

    def velocities(self, yaw_angles, yaw_rates):
        """Return (v_head (2,), yaw rate) that balance the wheel forces, m/s and rad/s."""
        p = self.p
        q = np.asarray(yaw_angles, dtype=float)
        qd = np.asarray(yaw_rates, dtype=float)
        centres, theta = self.link_poses(q)
        t = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        nrm = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
        s = -np.concatenate(([0.0], np.cumsum(qd)))        # link yaw rate minus the head's
        half = 0.5 * p.link_length_m
        # c_dot_k = v + omega * a_k + b_k, built link by link from the head.
        a = np.vstack([[0.0, 0.0], np.cumsum(-half * (nrm[:-1] + nrm[1:]), axis=0)])
        b = np.vstack([[0.0, 0.0], np.cumsum(-half * (s[:-1, None] * nrm[:-1]
                                                      + s[1:, None] * nrm[1:]), axis=0)])
        # M_k = c_t t t^T + c_n n n^T: the drag tensor of each segment.
        across = np.full(len(theta), p.drag_across)
        if p.head_drag_across >= 0.0:
            across[0] = p.head_drag_across
        m = (p.drag_along * t[:, :, None] * t[:, None, :]
             + across[:, None, None] * nrm[:, :, None] * nrm[:, None, :])
        r = centres - centres[0]
        u = np.stack([-r[:, 1], r[:, 0]], axis=1)           # u . w = r x w
        ma = np.einsum('kij,kj->ki', m, a)
        mb = np.einsum('kij,kj->ki', m, b)
        um = np.einsum('ki,kij->kj', u, m)
        lhs = np.empty((3, 3))
        lhs[:2, :2] = m.sum(axis=0)
        lhs[:2, 2] = ma.sum(axis=0)
        lhs[2, :2] = um.sum(axis=0)
        lhs[2, 2] = np.einsum('ki,ki->', u, ma) + p.drag_turn * len(theta)
        rhs = -np.concatenate([mb.sum(axis=0),
                               [np.einsum('ki,ki->', u, mb) + p.drag_turn * s.sum()]])
        sol = np.linalg.solve(lhs, rhs)
        return sol[:2], float(sol[2])

    def step(self, yaw_angles, yaw_rates, dt):
        """Advance dt seconds (midpoint rule) with the joints at yaw_angles moving at yaw_rates."""
        v1, w1 = self.velocities(yaw_angles, yaw_rates)
        x0, y0, yaw0 = self.x, self.y, self.yaw
        self.x, self.y = x0 + 0.5 * dt * v1[0], y0 + 0.5 * dt * v1[1]
        self.yaw = yaw0 + 0.5 * dt * w1
        mid = np.asarray(yaw_angles) + 0.5 * dt * np.asarray(yaw_rates)
        v, w = self.velocities(mid, yaw_rates)
        self.x, self.y, self.yaw = x0 + dt * v[0], y0 + dt * v[1], yaw0 + dt * w
        self.velocity, self.yaw_rate = v, w
        return v, w


def run_quasistatic(gait_params, duration_s=8.0, dt=1.0 / 240.0, model=None, settle_s=None,
                    feed_imu=False, joint_offset_rad=0.0):
    """
    Drive the quasi-static snake with a GaitGenerator; return a dict of metrics and traces.

    Metrics are over whole gait cycles after settle_s (default: the generator's ramp-in plus
    one cycle): head yaw rate peak and RMS (deg/s), speed (m/s) and heading drift (deg per
    cycle). Traces: t, head_yaw_rate (rad/s), and steady_head_yaw_rate (the window's part).
    feed_imu: give the generator the head's yaw and yaw rate each step (feedback modes).
    joint_offset_rad: added to every yaw joint after the gait, as a miscalibrated servo would.
    """
    if settle_s is None:
        from snake_sim.evaluation.episode import settle_time
        settle_s = settle_time(gait_params)
    from snake_gait.corrections import HeadSensors
    from snake_gait.generator import GaitGenerator  # local: keeps this module light
    gen = GaitGenerator(gait_params)
    body = QuasiStaticSnake(model or QuasiStaticParams(n_segments=gait_params.n_segments))
    n = gait_params.n_joints
    steps = int(round(duration_s / dt))
    t = np.empty(steps)
    rate = np.empty(steps)
    pos = np.empty((steps, 2))
    body_yaw = np.empty(steps)
    joint1 = np.empty(steps)
    sensors = None
    for i in range(steps):
        if feed_imu:
            sensors = HeadSensors(body.yaw, body.yaw_rate)
        out = gen.step(dt, sensors)
        body.step(out.positions[:n] + joint_offset_rad, out.velocities[:n], dt)
        joint1[i] = out.positions[0]
        t[i] = (i + 1) * dt
        rate[i] = body.yaw_rate
        centres, theta = body.link_poses(out.positions[:n])
        pos[i] = centres.mean(axis=0)
        body_yaw[i] = theta.mean()
    out = summarise(t, rate, pos, body_yaw, gait_params, settle_s)
    out['joint_1'] = joint1
    out['heading_trim'] = gen.heading_trim
    return out


def summarise(t, yaw_rate, com_xy, body_yaw, gait_params, settle_s):
    """Return the steady-state metrics over whole cycles after settle_s seconds."""
    omega = abs(gait_params.omega)
    period = 2.0 * math.pi / omega if omega > 0 else float(t[-1])
    cycles = max(1, int((t[-1] - settle_s) / period))
    sel = (t > settle_s) & (t <= settle_s + cycles * period)
    if sel.sum() < 2:
        raise ValueError(f'duration {t[-1]:.2f} s is too short: the ramp-in takes '
                         f'{settle_s:.2f} s and a cycle {period:.2f} s')
    r = np.degrees(yaw_rate[sel])
    i0, i1 = np.argmax(sel), len(sel) - 1 - np.argmax(sel[::-1])
    dist = float(np.hypot(*(com_xy[i1] - com_xy[i0])))
    span = float(t[i1] - t[i0])
    return {
        'head_yaw_rate_deg_s': {'peak': float(np.max(np.abs(r))),
                                'rms': float(np.sqrt(np.mean(r * r)))},
        'speed_m_s': dist / span if span > 0 else 0.0,
        'heading_drift_deg_per_cycle': float(np.degrees(body_yaw[i1] - body_yaw[i0])
                                             / (span / period)) if span > 0 else 0.0,
        'cycles': cycles,
        't': t,
        'head_yaw_rate': yaw_rate,
        'steady_head_yaw_rate': yaw_rate[sel],
    }
