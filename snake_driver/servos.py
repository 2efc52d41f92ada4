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
Hobby servo classes: their datasheet figures, and what the actuation chain does about them.

One table for the robot and the simulation: the driver compensates the servo class it is
told it drives (driver_node's servo_class, snake_driver.actuation.servo_chain), and the
simulation's servo model (snake_sim.physics.servo_model) is built from the same profiles.
docs/hardware.md has the table with the source of every figure.

What the chain takes from a profile (docs/gait.md, "The robot's command path"):
play_compensation_rad: the backlash inverse. After a reversal the servo crosses its play
  before the joint moves, and a servo closing on a target that stops stops half its
  deadband short of it; a target offset in the direction of motion by half the play plus
  half the deadband puts the joint where it was asked to be on both sides of a reversal.
"""

import dataclasses
import math

KG_CM = 0.0980665                   # N m per kg cm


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


def play_compensation_rad(prof: ServoProfile) -> float:
    """Return the backlash inverse's offset (rad): half the play plus half the deadband."""
    return 0.5 * prof.backlash_rad + 0.5 * prof.deadband_rad
