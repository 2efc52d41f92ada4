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
(docs/hardware.md has the table).
"""

import dataclasses
import math

import numpy as np
import numpy.typing as npt

KG_CM = 0.0980665                   # N m per kg cm
# The gear train's hold on the joint (PyBullet positionGain): stiff, a quarter of the error
# closed per step.
OUTPUT_GAIN = 0.25
# How far past its play a joint stalled by a load lets the servo run (the gear train's
# give), rad.
STALL_SLIP_RAD = math.radians(0.1)
# A small DC motor's mechanical time constant (an estimate: 10-20 ms is usual for the coreless
# and brushed motors of hobby servos).
MOTOR_TIME_CONSTANT_S = 0.015


def speed_of(seconds_per_60_deg: float) -> float:
    """Return a datasheet speed (s per 60 deg) as rad/s."""
    return math.radians(60.0) / seconds_per_60_deg


@dataclasses.dataclass(frozen=True)
class ServoProfile:
    """A servo class: datasheet figures (SI units) and where each comes from."""

    name: str
    description: str
    no_load_speed_rad_s: float
    stall_torque_n_m: float
    deadband_rad: float
    resolution_rad: float
    backlash_rad: float
    kp_per_s: float
    gear_friction_n_m: float
    sources: str
    estimates: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for f in ('no_load_speed_rad_s', 'stall_torque_n_m', 'kp_per_s'):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'servo profile {self.name}: {f} must be > 0, got {v}')
        for f in ('deadband_rad', 'resolution_rad', 'backlash_rad', 'gear_friction_n_m'):
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'servo profile {self.name}: {f} must be >= 0, got {v}')


# The seed calibration's 10 us per degree (config/calibration/): a pulse deadband in us
# becomes an angle with it.
US_PER_DEG = 10.0

PROFILES: dict[str, ServoProfile] = {
    'lx16a': ServoProfile(
        'lx16a', 'Hiwonder LX-16A serial bus servo at 7.4 V (on its bus, protocol lx16a)',
        no_load_speed_rad_s=speed_of(0.16), stall_torque_n_m=17.0 * KG_CM,
        deadband_rad=math.radians(0.24), resolution_rad=math.radians(0.24),
        backlash_rad=math.radians(0.5), kp_per_s=48.0, gear_friction_n_m=0.02,
        sources='Hiwonder LX-16A datasheet: 0.16 s/60 deg at 7.4 V, 17 kg cm stall, '
                '0.24 deg resolution (1000 steps over 240 deg)',
        estimates=('deadband: one resolution step', 'backlash: estimate, metal gears, '
                   'below the 1 deg measured on a plastic-geared hobby servo',
                   'kp_per_s and gear friction: estimates')),
    'hs422': ServoProfile(
        'hs422', 'Hitec HS-422 standard analogue servo at 6.0 V (on an SSC-32)',
        no_load_speed_rad_s=speed_of(0.16), stall_torque_n_m=4.1 * KG_CM,
        deadband_rad=math.radians(8.0 / US_PER_DEG), resolution_rad=0.0,
        backlash_rad=math.radians(1.0), kp_per_s=40.0, gear_friction_n_m=0.01,
        sources='Hitec HS-422 datasheet: 0.16 s/60 deg and 4.1 kg cm at 6.0 V, '
                'dead band 8 us',
        estimates=('backlash: the 1 deg estimated for a plastic-geared hobby servo '
                   '(K-power P0300 review, emagnusandersson.com/P0300)',
                   'deadband angle: 8 us at the seed calibration 10 us/deg',
                   'kp_per_s and gear friction: estimates')),
    'hs5645mg': ServoProfile(
        'hs5645mg', 'Hitec HS-5645MG digital servo at 6.0 V (on a Maestro)',
        no_load_speed_rad_s=speed_of(0.18), stall_torque_n_m=12.1 * KG_CM,
        deadband_rad=math.radians(2.0 / US_PER_DEG), resolution_rad=0.0,
        backlash_rad=math.radians(0.5), kp_per_s=80.0, gear_friction_n_m=0.02,
        sources='Hitec HS-5645MG datasheet: 0.18 s/60 deg and 12.1 kg cm at 6.0 V; '
                'digital dead band 2 us',
        estimates=('dead band 2 us: the digital class figure (1-2 us), not re-read from '
                   'the datasheet here', 'backlash: estimate, metal gears',
                   'kp_per_s (a digital servo loop is stiffer) and gear friction: '
                   'estimates')),
}


def profile(name: str) -> ServoProfile:
    """Return the servo profile called name (ValueError naming the known ones)."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f'servo_profile {name!r}: expected ideal or one of '
                         f'{", ".join(PROFILES)}') from None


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
