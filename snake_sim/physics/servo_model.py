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
Hobby servos as they are: deadband, resolution, backlash, loop lag, torque-speed line (pure).

    bank = ServoBank(PROFILES['lx16a'], n_joints)
    bank.reset(joint_positions)
    pos, vel, force = bank.command(targets_rad, joint_positions, joint_velocities, dt_s)
    # -> PyBullet POSITION_CONTROL per joint, every physics step (snake_sim.physics.sim)

One servo is a motor and gear train with a position loop, and play between it and the
joint that the loop does not see:

- resolution_rad: the loop sees the target and its position in steps of this size (the
  servo's ADC / command step; 0 = analogue, continuous);
- deadband_rad (full width): the motor is off while |target - position| <= deadband / 2;
  off means braked (its H-bridge shorts it), which holds the gear train up to stall torque;
- kp_per_s: outside the band the speed demand is kp x error, capped at the no-load speed:
  the loop's lag is a first-order one of time constant 1 / kp;
- torque-speed line: driving, the motor gives at most stall x (1 - |speed| / no-load
  speed), so a loaded servo is slower than its no-load speed;
- backlash_rad (full play) as lost motion: the joint stays where the gear train last left
  it until the servo, after a reversal, has crossed the play and pushes it from the other
  side (a play operator); a slow reversal shows the play as hysteresis. The play is
  lumped: gear mesh, the output spline and horn, what the potentiometer does not see.
  Simplified: a load does not move the joint across the play (the fixed physics step
  cannot resolve the impacts a free joint would make); the gear train holds it stiffly
  (OUTPUT_GAIN) up to the motor's torque;
- gear_friction_n_m: all that holds a servo that gets no pulse (a NaN target): limp.

Profiles carry their datasheet values and the source of each; an estimate says so
(snake_driver.servos, the driver's own table; docs/hardware.md has it).
"""

import math

import numpy as np
import numpy.typing as npt
# The profiles are the driver's (one table for the robot's compensation and this model).
from snake_driver.servos import KG_CM, profile, PROFILES  # noqa: F401
from snake_driver.servos import ServoProfile, speed_of, US_PER_DEG  # noqa: F401

# The gear train's hold on the joint (PyBullet positionGain): stiff, a quarter of the error
# closed per step.
OUTPUT_GAIN = 0.25
# How far past its play a joint stalled by a load lets the servo run (the gear train's
# give), rad.
STALL_SLIP_RAD = math.radians(0.1)
# A small DC motor's mechanical time constant (an estimate: 10-20 ms is usual for the coreless
# and brushed motors of hobby servos).
MOTOR_TIME_CONSTANT_S = 0.015


def _quantise(x: npt.NDArray[np.float64], step: float) -> npt.NDArray[np.float64]:
    return np.round(x / step) * step if step > 0.0 else x


class ServoBank:
    """
    n servos of one profile, as position motor commands for PyBullet, every physics step.

    State: each servo's own position (motor_rad, what its loop sees, rad at the joint) and
    where its gear train holds the joint (output_rad). command() returns (target positions
    rad, target velocities rad/s, force limits N m) for POSITION_CONTROL with
    OUTPUT_GAIN: the gear train holds the joint stiffly at output_rad, up to the force.
    """

    def __init__(self, prof: ServoProfile, n: int) -> None:
        """Make n servos at rest at angle 0."""
        self.profile = prof
        self.motor_rad = np.zeros(n)
        self.output_rad = np.zeros(n)
        self.speed_rad_s = np.zeros(n)

    def reset(self, positions: npt.ArrayLike) -> None:
        """Put each servo and its output where the joint is (the play centred)."""
        self.motor_rad = np.array(positions, dtype=float)
        self.output_rad = self.motor_rad.copy()
        self.speed_rad_s = np.zeros(self.motor_rad.shape)

    def command(self, targets: npt.ArrayLike, q: npt.ArrayLike, qd: npt.ArrayLike,
                dt_s: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64],
                                      npt.NDArray[np.float64]]:
        """
        Return (position, velocity, force limit) per joint for one physics step of dt_s.

        targets: the servo targets, rad (NaN: no pulse); q, qd: the joint angles (rad) and
        speeds (rad/s) now.
        """
        p = self.profile
        tgt = np.asarray(targets, dtype=float)
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        h = p.backlash_rad / 2.0
        limp = ~np.isfinite(tgt)
        # A joint held back by a load beyond the servo's torque holds the servo back too.
        m = np.clip(self.motor_rad, q - h - STALL_SLIP_RAD, q + h + STALL_SLIP_RAD)
        err = _quantise(np.where(limp, m, tgt), p.resolution_rad) - _quantise(
            m, p.resolution_rad)
        drive = (np.abs(err) > p.deadband_rad / 2.0 + 1e-12) & ~limp
        w0 = p.no_load_speed_rad_s
        demand = np.where(drive, np.clip(p.kp_per_s * err, -w0, w0), 0.0)
        m = m + demand * dt_s
        # Lost motion: the output moves only when the servo pushes it at an edge of the play.
        out = np.where(limp, q, np.clip(self.output_rad, m - h, m + h))
        out_vel = (out - self.output_rad) / dt_s
        self.motor_rad, self.output_rad = np.where(limp, q, m), out

        # The motor's speed for its torque-speed line: the joint's, through the motor's
        # mechanical time constant.
        self.speed_rad_s += (qd - self.speed_rad_s) * min(1.0, dt_s / MOTOR_TIME_CONSTANT_S)
        line = p.stall_torque_n_m * np.clip(1.0 - np.abs(self.speed_rad_s) / w0, 0.0, 1.0)
        driving = drive & (out_vel * demand > 0.0)
        force = np.where(limp, p.gear_friction_n_m,
                         np.where(driving, line, p.stall_torque_n_m))
        return out, np.where(limp, 0.0, out_vel), force
