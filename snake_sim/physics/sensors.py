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
The head IMU and the command path to the servos as a real robot has them (pure, no rclpy).

ImuModel turns the simulator's exact head motion into what an IMU driver would publish:
samples at imu_rate_hz, each delivered imu_latency_s after it was taken, the gyro with
white noise, a constant bias and a bias random walk, and the orientation exact, integrated
from the measured gyro (so it drifts with the bias) or absent. sim_node, the in-process
pipeline (run_episode with pipeline=True) and the joint_commands replay all use it, and the
same command path (snake_sim.physics.actuation: the ideal one, or the robot's chain, link
and board), so the three paths see the same sensors and the same actuators
(docs/simulation.md, "Sensor model").
"""

import collections
import math
import typing

import numpy as np

if typing.TYPE_CHECKING:
    from snake_sim.physics.params import SimParams

Vec = typing.Sequence[float] | np.ndarray


_EPS_S = 1e-9
ZERO_COVARIANCE = (0.0,) * 9
ABSENT_COVARIANCE = (-1.0,) + (0.0,) * 8   # sensor_msgs/Imu: this field is not provided


class ImuSample(typing.NamedTuple):
    """
    One head IMU sample as delivered: head frame, SI units.

    t_s: when it was taken (sim time, s; the message stamp); delivery_s: when it reaches
    the bus (t_s + imu_latency_s, s); orientation: quaternion xyzw in the world, or None when
    the IMU gives none; angular_velocity: gyro as measured (bias and noise included), rad/s;
    linear_acceleration: specific force, m/s^2.
    """

    t_s: float
    delivery_s: float
    orientation: typing.Optional[tuple[float, ...]]
    angular_velocity: tuple[float, ...]
    linear_acceleration: tuple[float, ...]


def advance(next_t: float, period: float, now: float) -> float:
    """Return the next due time after next_t: next_t + period, or now + period if behind."""
    next_t += period
    return next_t if next_t > now else now + period


class GyroFilter:
    """
    A MEMS gyro's digital low-pass filter: second-order Butterworth, run at every physics step.

    A MEMS gyro samples far faster than it outputs (the MPU-6050 at 1 kHz) and filters
    before it decimates (its DLPF_CFG: 256 to 5 Hz), so that vibration above the output
    rate's Nyquist frequency is not folded into the rates it gives. Without it, the 50 Hz
    staircase of a PWM servo board, sampled at 100 Hz on the physics steps, folds into the
    gait's harmonics, which the feedback correction then learns to cancel. bandwidth_hz,
    step_s: the corner and the physics step (bilinear transform, the corner pre-warped).
    The first input sets the state at rest there (no start-up transient).
    """

    def __init__(self, bandwidth_hz: float, step_s: float) -> None:
        """Set up the filter's coefficients; its state starts at the first input."""
        k = math.tan(math.pi * bandwidth_hz * step_s)
        norm = 1.0 / (1.0 + math.sqrt(2.0) * k + k * k)
        self.b0 = k * k * norm
        self.b1 = 2.0 * self.b0
        self.a1 = 2.0 * (k * k - 1.0) * norm
        self.a2 = (1.0 - math.sqrt(2.0) * k + k * k) * norm
        self._z: list[list[float]] | None = None

    def __call__(self, x: Vec) -> tuple[float, ...]:
        """Filter one step's rates (rad/s, per axis); return the filtered rates."""
        b0, b1, a1, a2 = self.b0, self.b1, self.a1, self.a2
        if self._z is None:       # at rest at the first input: z1 = (1 - b0) x, z2 = (b0 - a2) x
            self._z = [[(1.0 - b0) * float(v), (b0 - a2) * float(v)] for v in x]
        out = []
        for v, z in zip(x, self._z):
            v = float(v)
            y = b0 * v + z[0]
            z[0] = b1 * v - a1 * y + z[1]
            z[1] = b0 * v - a2 * y
            out.append(y)
        return tuple(out)


class ImuModel:
    """
    The head IMU of SimParams (imu_* and gyro_* fields, sensor_seed): samples, delays, noise.

    Call update(t_s, read) after every physics step, read() returning the exact (quaternion
    xyzw, gyro rad/s, specific force m/s^2) in the head frame (SnakeSim.imu); it is called
    only when a sample is due, or at every step with imu_bandwidth_hz (the gyro's filter,
    GyroFilter, runs at every step). update returns the samples whose delivery time has
    come, oldest first. With the defaults every sample is the exact state, delivered at once.
    """

    def __init__(self, params: 'SimParams') -> None:
        """Build the model from a snake_sim.physics.params.SimParams."""
        self.period_s = 1.0 / params.imu_rate_hz
        self.latency_s = params.imu_latency_s
        self.noise = params.gyro_noise_rad_s
        self.walk = params.gyro_bias_walk_rad_s_per_sqrt_s
        self.bias0 = params.gyro_bias_rad_s
        self.orientation = params.imu_orientation
        self._ideal = self.noise == 0.0 and self.walk == 0.0 and self.bias0 == 0.0
        self._rng = np.random.default_rng(params.sensor_seed)
        self.bias = np.full(3, float(self.bias0))
        self._next = 0.0
        self._last_t = 0.0
        self._yaw_error = 0.0
        self._queue: collections.deque[ImuSample] = collections.deque()
        self.samples_taken = 0
        self._filter = GyroFilter(params.imu_bandwidth_hz, params.dt_s) \
            if params.imu_bandwidth_hz > 0.0 else None

    def update(self, t_s: float,
               read: typing.Callable[[], tuple[Vec, Vec, Vec]]) -> list[ImuSample]:
        """Take a sample if one is due at t_s (s); return the samples delivered by t_s."""
        if self._filter is not None:
            quat, gyro, acc = read()
            gyro = self._filter(gyro)
            if t_s + _EPS_S >= self._next:
                self._next = advance(self._next, self.period_s, t_s)
                self._queue.append(self.measure(t_s, quat, gyro, acc))
        elif t_s + _EPS_S >= self._next:
            self._next = advance(self._next, self.period_s, t_s)
            self._queue.append(self.measure(t_s, *read()))
        out = []
        queue = self._queue
        while queue and t_s + _EPS_S >= queue[0].delivery_s:
            out.append(queue.popleft())
        return out

    def measure(self, t_s: float, quat: Vec, gyro: Vec, acc: Vec) -> ImuSample:
        """Return the ImuSample taken at t_s from the exact quat, gyro and acc (head frame)."""
        self.samples_taken += 1
        dt = max(t_s - self._last_t, 0.0)
        self._last_t = t_s
        if self._ideal:
            measured = tuple(float(v) for v in gyro)
        else:
            if self.walk > 0.0:
                self.bias = self.bias + self.walk * math.sqrt(dt) * self._rng.standard_normal(3)
            noise = self.noise * self._rng.standard_normal(3) if self.noise > 0.0 else 0.0
            measured = tuple(float(v) for v in np.asarray(gyro, dtype=float) + self.bias + noise)
        q: tuple[float, ...] | None
        if self.orientation == 'absent':
            q = None
        elif self.orientation == 'integrated':
            # The yaw a gyro integrator reports drifts by the integral of the gyro's error.
            self._yaw_error += (measured[2] - float(gyro[2])) * dt
            q = _rotate_about_z(quat, self._yaw_error)
        else:
            q = tuple(float(v) for v in quat)
        return ImuSample(float(t_s), float(t_s) + self.latency_s, q, measured,
                         tuple(float(v) for v in acc))

    def angular_velocity_covariance(self, t_s: float) -> tuple[float, ...]:
        """Return the gyro's error covariance (row-major 3x3, (rad/s)^2) at sim time t_s."""
        var = self.noise ** 2 + self.bias0 ** 2 + self.walk ** 2 * max(t_s, 0.0)
        return (var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, var)

    def orientation_covariance(self, t_s: float) -> tuple[float, ...]:
        """
        Return the orientation's error covariance (row-major 3x3, rad^2) at sim time t_s.

        Exact: zeros; absent: -1 first (the sensor_msgs/Imu convention); integrated: the
        mean square yaw error after t_s of integrating bias, noise and walk (roll, pitch exact).
        """
        if self.orientation == 'absent':
            return ABSENT_COVARIANCE
        if self.orientation == 'exact':
            return ZERO_COVARIANCE
        t = max(t_s, 0.0)
        var = ((self.bias0 * t) ** 2 + self.noise ** 2 * self.period_s * t
               + self.walk ** 2 * t ** 3 / 3.0)
        return (0.0,) * 8 + (var,)


def _rotate_about_z(q: Vec, angle: float) -> tuple[float, float, float, float]:
    # Rz(angle) * q: the same attitude, its yaw off by angle.
    x, y, z, w = (float(v) for v in q)
    s, c = math.sin(angle / 2.0), math.cos(angle / 2.0)
    return (c * x - s * y, c * y + s * x, c * z + s * w, c * w - s * z)
