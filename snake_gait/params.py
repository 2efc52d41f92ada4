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
Gait parameters: one frozen dataclass, validated on construction.

Every error names the field, the value and the allowed range, so a bad YAML file or a bad
`ros2 param set` is answered with a reason. Units: rad, rad/s, rad/s^2, s.
Each field is declared once, with its description, unit and range (snake_common.fields): the
node's parameter descriptors and the README table are derived from it.
"""

import dataclasses
import math
import typing

from snake_common.body import body_field
from snake_common.fields import dep, field, ref, validate
from snake_common.joints import DEFAULT_N_SEGMENTS
from snake_common.validation import one_of
from snake_gait import serpenoid
from snake_gait.registry import correction_modes, gait_names, OMEGA_MAX_RAD_S

# The gaits registered at import (snake_gait.gaits); validation asks the registry itself, so
# a gait registered later is accepted too.
GAITS = gait_names()
FEEDBACK_HARMONICS_MAX = 12


@dataclasses.dataclass(frozen=True)
class GaitParams:
    """
    Everything that shapes the gait; live inputs omega, alpha and gamma are targets.

    omega: temporal frequency of the wave, rad/s; positive moves the snake forward.
    alpha: joint amplitude, rad (alpha = 2 a |sin(beta / 2)| for winding angle a).
    kn: number of body waves along the snake; gives beta = 2 pi kn / n_segments.
    beta: phase step between joints, rad; 0.0 means "derive it from kn".
    gamma: joint bias, rad; positive turns the snake left (counter-clockwise from above).
    head_correction: 'off', 'fixed' (g, h given), 'kinematic' (g = 1, h from beta), and the
        modes registered in snake_gait.correction_modes ('tuned', 'feedback').
    correction_gain, correction_phase: the fixed correction's coupling factors g and h
        (amplitude scale; phase in units of beta, 2 pi / beta periodic); the old keywords g
        and h still work, with a DeprecationWarning.
    turn_k, turn_h: the fixed correction's turning term, -turn_k gamma cos(2 (turn_h beta -
        phase)); third_k, third_h: its third harmonic, -third_k a cos(3 (third_h beta -
        phase)) (snake_gait.serpenoid.harmonic_term); 0.0 = none.
    joint_limit_rad: every target stays within +-joint_limit_rad.
    servo_max_speed_rad_s: no target moves faster than this (the servo's speed): a hard slew
        limit applied last, so no change of anything can make a target jump.
    omega_accel_rad_s2, alpha_rate_rad_s, gamma_rate_rad_s: how fast the live inputs follow
        their targets.
    transition_s: blend time when the gait, the correction or the wave shape changes.
    caterpillar_kn, caterpillar_offset: waves along the pitch joints, and d0/d.
    sidewinding_phase_offset_rad: sidewinding and turn_in_place: the pitch wave's phase lead
        over the yaw wave, rad; its sign sets the side (sidewinding) or the sense of rotation
        (turn_in_place).
    pitch_amplitude_ratio: sidewinding and turn_in_place: the pitch wave's amplitude over
        alpha.
    sidewinding_kn: sidewinding and turn_in_place: body waves along the snake (their own kn:
        1.5 sidewinds straighter than serpentine's 1 on the simulated snake).
    correction_table: path of the tuned-correction table (YAML), '' for the packaged one.
    feedback_learning_rate, feedback_harmonics, feedback_lag_s, feedback_max_rad: the
        feedback mode's learned per-phase feed-forward on joint 1 (snake_gait.adaptive.
        PhaseLearner): the fraction of the residual head swing removed per gait cycle, the
        harmonics of the gait phase learned (1 .. feedback_harmonics), the plant lag of its
        model (servo and command path, s) and the bound on the learned amplitude (rad).
    gyro_bias_window_s: standing still this long (after a short settle) estimates the head
        gyro's bias; at start, in the modes that use the head IMU, a snake with a gyro-only
        IMU waits for that estimate before the gait ramps in.
    heading_hold, heading_hold_kp, heading_hold_ki, heading_hold_max_rad: in the tuned and
        feedback modes, with a head IMU, a PI trim of gamma (rad per rad of heading error, and
        per rad s; bounded) keeps the direction of travel while gamma is commanded 0 (the
        prototype drifted about 5 deg per cycle).
    """

    n_segments: int = body_field('n_segments')      # snake_common.body
    gait: str = field('serpentine', 'the gait, one of the registered gaits (snake_gait.gaits): '
                      + ', '.join(GAITS), check=False)
    omega: float = field(0.0, 'wave frequency; positive = forward (head first)', 'rad/s',
                         -OMEGA_MAX_RAD_S, OMEGA_MAX_RAD_S)
    alpha: float = field(math.radians(30.0), 'joint amplitude', 'rad', 0.0,
                         ref('joint_limit_rad', math.pi))
    kn: float = field(1.0, 'number of body waves along the snake (beta = 2 pi kn / n_segments)',
                      'waves', 0.0, dep('n_segments / 2', 32.0), low_open=True, min_on=1e-3,
                      note='at least 0.001')
    beta: float = field(0.0, 'phase step between neighbouring joints', 'rad', 0.0, math.pi,
                        note='0.0 = derive from kn, else at least 0.001',
                        min_on=1e-3)
    gamma: float = field(0.0, 'joint bias; positive turns left', 'rad',
                         dep('-joint_limit_rad', -math.pi), ref('joint_limit_rad', math.pi))
    head_correction: str = field('off', 'head correction mode: off, fixed, kinematic, tuned, '
                                 'feedback; a bare `head_correction:=off` (YAML false) means '
                                 'off', check=False)
    correction_gain: float = field(1.0, 'fixed correction: amplitude coupling factor g (times '
                                   'the winding angle)', '', 0.0, 5.0)
    correction_phase: float = field(8.28, 'fixed correction: phase coupling factor h, in units '
                                    'of beta (periodic in 2 pi / beta)', '', 0.0, 64.0)
    turn_k: float = field(0.0, 'fixed correction: turning term amplitude, rad per rad of gamma',
                          '', 0.0, 5.0)
    turn_h: float = field(0.0, 'fixed correction: turning term phase, in units of beta '
                          '(periodic in pi / beta)', '', -64.0, 64.0)
    third_k: float = field(0.0, 'fixed correction: third-harmonic amplitude, times the winding '
                           'angle', '', 0.0, 5.0)
    third_h: float = field(0.0, 'fixed correction: third-harmonic phase, in units of beta', '',
                           -64.0, 64.0)
    joint_limit_rad: float = field(math.pi / 2.0, 'every joint target stays within +- this',
                                   'rad', 0.0, math.pi, low_open=True)
    servo_max_speed_rad_s: float = field(6.0, 'servo speed: no target moves faster', 'rad/s',
                                         0.0, 100.0, low_open=True)
    omega_accel_rad_s2: float = field(2.0, 'how fast omega follows its target', 'rad/s^2', 0.0,
                                      1000.0, low_open=True)
    alpha_rate_rad_s: float = field(0.5, 'how fast alpha follows its target', 'rad/s', 0.0,
                                    100.0, low_open=True)
    gamma_rate_rad_s: float = field(0.5, 'how fast gamma follows its target', 'rad/s', 0.0,
                                    100.0, low_open=True)
    transition_s: float = field(2.0, 'blend time for gait, correction and wave-shape changes',
                                's', 0.0, 60.0)
    caterpillar_kn: float = field(1.0, 'caterpillar gait: waves along the pitch joints',
                                  'waves', 0.0, dep('(n_segments - 1) / 2', 31.5),
                                  low_open=True)
    caterpillar_offset: float = field(0.0, 'caterpillar gait: offset d0/d of the first joint, '
                                      'in joints', 'joints', -64.0, 64.0)
    sidewinding_phase_offset_rad: float = field(
        math.pi / 2.0, 'sidewinding and turn_in_place: phase lead of the pitch wave over the '
        'yaw wave; its sign sets the side (the sense of rotation)', 'rad', -math.pi, math.pi)
    pitch_amplitude_ratio: float = field(0.5, 'sidewinding and turn_in_place: pitch wave '
                                         'amplitude over alpha', '', 0.0, 2.0)
    sidewinding_kn: float = field(1.5, 'sidewinding and turn_in_place: body waves along the '
                                  'snake', 'waves', 0.0, dep('n_segments / 2', 32.0),
                                  low_open=True)
    correction_table: str = field('', 'tuned correction table (YAML); empty = the packaged one')
    feedback_learning_rate: float = field(0.5, 'feedback correction: fraction of the residual '
                                          'head swing removed per gait cycle by the learned '
                                          'feed-forward (0 = learning off)', '', 0.0, 1.0)
    feedback_harmonics: int = field(11, 'feedback correction: harmonics of the gait phase '
                                    'learned, 1 .. this', '', 1, FEEDBACK_HARMONICS_MAX)
    feedback_lag_s: float = field(0.03, 'feedback correction: lag from joint-1 command to head '
                                  'motion in the plant model (servo, command path)', 's', 0.0,
                                  0.5)
    feedback_max_rad: float = field(0.35, 'feedback correction: largest learned amplitude on '
                                    'joint 1', 'rad', 0.0, math.pi,
                                    note='at most joint_limit_rad is used')
    gyro_bias_window_s: float = field(1.0, 'head gyro bias: standing still this long estimates '
                                      'it (the gait waits for it at start with a gyro-only '
                                      'IMU)', 's', 0.1, 60.0)
    heading_hold: bool = field(True, 'tuned/feedback modes with a head IMU: trim gamma to keep '
                               'the direction of travel while gamma is commanded 0')
    heading_hold_kp: float = field(0.1, 'heading hold: gamma trim per rad of heading error',
                                   'rad/rad', 0.0, 10.0)
    heading_hold_ki: float = field(0.03, 'heading hold: integral gain', 'rad/(rad s)', 0.0,
                                   10.0)
    heading_hold_max_rad: float = field(0.1, 'heading hold: largest gamma trim', 'rad', 0.0,
                                        0.5)

    def __post_init__(self) -> None:
        if self.head_correction is False:
            # YAML (a params file, `-p head_correction:=off`, `ros2 param set`) reads a bare
            # off as false: false means off.
            object.__setattr__(self, 'head_correction', 'off')
        validate(self)   # every field's range, from its metadata (snake_common.fields)
        one_of('gait', self.gait, gait_names())     # the registry, as it is now
        if isinstance(self.head_correction, bool):
            raise ValueError(f'head_correction = {self.head_correction!r} is not allowed: it '
                             'must be one of ' + ', '.join(correction_modes()) + ' (YAML reads '
                             'a bare on, yes or true as true: quote the mode)')
        one_of('head_correction', self.head_correction, correction_modes())
        lim = self.joint_limit_rad
        if self.alpha + abs(self.gamma) > lim + 1e-12:
            raise ValueError(
                f'alpha + |gamma| = {self.alpha + abs(self.gamma):.4f} rad is not allowed: it '
                f'must not exceed joint_limit_rad = {lim:.4f} rad (alpha = {self.alpha!r}, '
                f'gamma = {self.gamma!r})')

    @classmethod
    def from_winding(cls, a: float, kn: float = 1.0, n_segments: int = DEFAULT_N_SEGMENTS,
                     **kwargs: typing.Any) -> 'GaitParams':
        """Build params from the winding angle a (rad) and kn, as the thesis states its gait."""
        beta = serpenoid.beta_from_kn(kn, n_segments)
        return cls(n_segments=n_segments, kn=kn,
                   alpha=serpenoid.alpha_from_winding(a, beta), **kwargs)

    @property
    def n_joints(self) -> int:
        """Return the number of joints on each axis (yaw or pitch): n_segments - 1."""
        return self.n_segments - 1

    @property
    def beta_rad(self) -> float:
        """Return the phase step between joints, rad (beta, or 2 pi kn / n_segments)."""
        if self.beta > 0.0:
            return self.beta
        return serpenoid.beta_from_kn(self.kn, self.n_segments)

    @property
    def caterpillar_beta_rad(self) -> float:
        """Return the phase step between pitch joints in the caterpillar gait, rad."""
        return 2.0 * math.pi * self.caterpillar_kn / self.n_joints

    @property
    def sidewinding_beta_rad(self) -> float:
        """Return the phase step between joints in sidewinding and turn_in_place, rad."""
        return serpenoid.beta_from_kn(self.sidewinding_kn, self.n_segments)

    @property
    def winding_angle(self) -> float:
        """Return the winding angle a (rad) of the target alpha."""
        return serpenoid.winding_from_alpha(self.alpha, self.beta_rad)

    def replace(self, **changes: typing.Any) -> 'GaitParams':
        """Return a validated copy with changes applied (old field names accepted)."""
        return dataclasses.replace(self, **changes)
