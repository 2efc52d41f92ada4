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
The physics-rate series of a run (SeriesRecorder): the in-process episode's and sim_node's.

One row per physics step of the simulator's ground truth (and the gait's values, when
known), the derived series (head, tail, centre of mass, virtual chassis, IMU) added after
the run, vectorised. Both snake_sim.evaluation.episode and sim_node's loop
(snake_sim.physics.loop) record with it.
"""

import math

import numpy as np

from snake_common import quaternion

# Series recorded every physics step (name -> shape of one sample; n = segments). The
# rest (head_xyz, head_vel, head_yaw, head_yaw_rate, tail_xy, com_xy, com_vel, body_yaw,
# imu_angvel, imu_acc) is derived from them after the run, vectorised.
_SCALARS = ('t', 'phase', 'omega', 'alpha', 'gamma', 'correction')
_JOINT_SERIES = ('joint_targets', 'joint_target_vel', 'joint_positions', 'joint_velocities',
                 'joint_efforts')


class SeriesRecorder:
    """
    The physics-rate series of a run, one row per physics step (episode and sim_node).

    record(sim, out, phase) after each step: the simulator's ground truth, and the gait's
    values from out (a GaitOutput; None: the gait columns are NaN, to be filled with
    set_gait) with phase unwrapped (rad). series(sim_params) returns the arrays, trimmed,
    with the derived series added. Grows as needed beyond capacity rows.
    """

    def __init__(self, n_joints, n_segments, capacity=4096):
        """Preallocate capacity rows for n_joints joints and n_segments segments."""
        self.n = 0
        cap = max(1, int(capacity))
        self._data = {k: np.zeros(cap) for k in _SCALARS}
        self._data.update({k: np.zeros((cap, n_joints)) for k in _JOINT_SERIES})
        self._data['seg_xyz'] = np.zeros((cap, n_segments, 3))
        self._data['seg_vel'] = np.zeros((cap, n_segments, 3))
        self._data['seg_quat'] = np.zeros((cap, n_segments, 4))
        self._data['head_angvel'] = np.zeros((cap, 3))

    def record(self, sim, out=None, phase=math.nan):
        """Append the state after the step just made (sim: a SnakeSim)."""
        i = self.n
        series = self._data
        if i >= series['t'].shape[0]:
            for k, v in series.items():
                series[k] = np.concatenate([v, np.zeros_like(v)])
        self.n = i + 1
        series['t'][i] = sim.time_s
        series['seg_xyz'][i] = sim._pos
        series['seg_vel'][i] = sim._vel
        series['seg_quat'][i] = sim._quat
        series['head_angvel'][i] = sim._hw
        series['joint_targets'][i] = sim._targets
        js = sim._js
        series['joint_positions'][i] = [j[0] for j in js]
        series['joint_velocities'][i] = [j[1] for j in js]
        series['joint_efforts'][i] = [j[3] for j in js]
        if out is None:
            for k in ('phase', 'omega', 'alpha', 'gamma', 'correction'):
                series[k][i] = math.nan
            series['joint_target_vel'][i] = sim._target_vel
            return
        series['phase'][i] = phase
        series['omega'][i] = out.omega
        series['alpha'][i] = out.alpha
        series['gamma'][i] = out.gamma
        series['correction'][i] = out.correction
        series['joint_target_vel'][i] = out.velocities

    def set_gait(self, times_s, phase, omega, alpha, gamma, correction):
        """
        Fill the gait columns from gait reports: each row takes the last one before it.

        times_s: when each report took effect (s, sim time, increasing); phase: the gait's
        phase (rad, wrapped or not: unwrapped here). Rows before the first stay NaN.
        """
        t = self._data['t'][:self.n]
        k = np.searchsorted(np.asarray(times_s, dtype=float), t - 1e-9, side='left') - 1
        have = k >= 0
        values = {'phase': np.unwrap(np.asarray(phase, dtype=float)), 'omega': omega,
                  'alpha': alpha, 'gamma': gamma, 'correction': correction}
        for name, v in values.items():
            col = np.full(self.n, math.nan)
            col[have] = np.asarray(v, dtype=float)[k[have]]
            self._data[name][:self.n] = col

    def series(self, sim_params):
        """Return the arrays recorded (trimmed to the rows recorded) and the derived ones."""
        out = {k: v[:self.n] for k, v in self._data.items()}
        _derive(out, sim_params)
        return out


def _derive(series, sp):
    """Add the derived series: head, tail, centre of mass, virtual chassis, IMU."""
    from scipy.spatial.transform import Rotation
    from snake_sim.physics.params import GRAVITY_M_S2
    xyz, vel, quat = series['seg_xyz'], series['seg_vel'], series['seg_quat']
    series['head_xyz'] = xyz[:, 0]
    series['head_vel'] = vel[:, 0]
    series['head_quat'] = quat[:, 0]
    series['tail_xy'] = xyz[:, -1, :2]
    # Equal segment masses: the centre of mass of the segments is their mean.
    series['com_xy'] = xyz[:, :, :2].mean(axis=1)
    series['com_vel'] = vel[:, :, :2].mean(axis=1)
    yaw = quaternion.yaws(quat)
    series['head_yaw'] = yaw[:, 0]
    series['body_yaw'] = np.arctan2(np.sin(yaw).sum(axis=1), np.cos(yaw).sum(axis=1))
    series['head_yaw_rate'] = series['head_angvel'][:, 2]
    # IMU in the head's frame: R^T w, and R^T (dv/dt + g) with the step's backward difference.
    # Thousands of quaternions at once: scipy's Rotation is 4x faster than the numpy expression.
    r = Rotation.from_quat(series['head_quat']).as_matrix()    # (steps, 3, 3)
    series['imu_angvel'] = np.einsum('tji,tj->ti', r, series['head_angvel'])
    acc = np.diff(series['head_vel'], axis=0, prepend=np.zeros((1, 3))) * sp.physics_rate_hz
    acc[:, 2] += GRAVITY_M_S2
    series['imu_acc'] = np.einsum('tji,tj->ti', r, acc)
