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
The gait registry: every gait is one class registered by name (docs/gait.md, "Gaits").

A gait class is built once per change of its parameters, factory(params) with the
GaitParams in force, and gives

    waveform(phase, omega, alpha, gamma, rates) -> (positions, velocities)

new numpy arrays of 2 (n_segments - 1) joints, all yaw then all pitch (snake_common.joints
order): the plain law for the live inputs (phase rad, omega rad/s, alpha rad, gamma rad as
an array, one per yaw joint, travelling down the body with the wave; rates = (alpha's rate
rad/s, gamma's rates rad/s per yaw joint)). Velocities are the analytic time derivative.

    register_gait(name, factory, fields=(), head_correction=False)

fields: the GaitParams fields the gait reads besides the common ones (n_segments, kn/beta);
a change of any of them blends the old and the new waveform over transition_s.
head_correction: the gait takes the head correction on joint 1 (serpentine only: the
correction cancels the head's swing of lateral undulation). The generator
(snake_gait.generator) adds the ramps, the blending between gaits and the slew limit.
"""

import math
import typing

import numpy as np

from snake_gait import registry

if typing.TYPE_CHECKING:
    from snake_gait.params import GaitParams

# (alpha's rate, gamma's rates per yaw joint), as the generator hands them over.
Rates = tuple[float, np.ndarray]
Wave = tuple[np.ndarray, np.ndarray]


class Gait(typing.Protocol):
    """What a gait factory returns: the waveform of every joint."""

    def waveform(self, phase: float, omega: float, alpha: float, gamma: np.ndarray,
                 rates: Rates) -> Wave:
        """Return (positions, velocities), rad and rad/s, yaw then pitch: new arrays."""


class GaitInfo(typing.NamedTuple):
    """A registered gait: its factory, the GaitParams fields it reads, its correction."""

    factory: typing.Callable[['GaitParams'], 'Gait']
    fields: tuple[str, ...]
    head_correction: bool


_GAITS: dict[str, GaitInfo] = {}


def register_gait(name: str, factory: typing.Callable[['GaitParams'], Gait],
                  fields: typing.Iterable[str] = (), head_correction: bool = False) -> None:
    """
    Add (or replace) a gait: factory(params) returns an object with waveform().

    fields: names of the GaitParams fields the gait reads (its own parameters); a change of
    one of them blends the waveforms. Raises ValueError for a name that is not a non-empty
    string.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f'gait name = {name!r} is not allowed: it must be a non-empty string')
    _GAITS[name] = GaitInfo(factory, tuple(fields), bool(head_correction))
    registry.add_gait(name)


def gait_names() -> tuple[str, ...]:
    """Return the names of the registered gaits, in registration order."""
    return registry.gait_names()


def gait_info(name: str) -> GaitInfo:
    """Return the GaitInfo of a registered gait; raises KeyError for an unknown name."""
    return _GAITS[name]


def make_gait(params: 'GaitParams') -> Gait:
    """Return the gait object of params.gait, built with params."""
    return _GAITS[params.gait].factory(params)


def _yaw_wave(k_beta: np.ndarray, phase: float, omega: float, alpha: float,
              gamma: np.ndarray, rates: Rates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the yaw joints' serpenoid wave: positions, velocities and the wave's argument.

    yaw_k = alpha sin(k_beta_k - phase) + gamma_k (serpenoid.serpentine, inlined with the
    joint phases cached: this runs every tick); rates = (alpha's rate, gamma's rates).
    """
    alpha_rate, gamma_rate = rates
    arg = k_beta - phase
    s = np.sin(arg)
    pos = alpha * s + gamma
    vel = (-alpha * omega) * np.cos(arg) + gamma_rate
    if alpha_rate:
        vel += alpha_rate * s
    return pos, vel, arg


class Serpentine:
    """
    Lateral undulation (Hirose's serpenoid), on the yaw joints; pitch joints straight.

    yaw_k = alpha sin((k - 1) beta - phase) + gamma_k, pitch_k = 0.
    """

    def __init__(self, params: 'GaitParams') -> None:
        n = params.n_joints
        self._k_beta = np.arange(n) * params.beta_rad
        self._zeros = np.zeros(n)

    def waveform(self, phase: float, omega: float, alpha: float, gamma: np.ndarray,
                 rates: Rates) -> Wave:
        """Return (positions, velocities), rad and rad/s, yaw then pitch: new arrays."""
        z = self._zeros
        pos, vel, _arg = _yaw_wave(self._k_beta, phase, omega, alpha, gamma, rates)
        return np.concatenate((pos, z)), np.concatenate((vel, z))


class Caterpillar:
    """
    Gonzalez-Gomez's vertical travelling wave on the pitch joints; yaw joints steer.

    pitch_k = alpha sin((k - 1 + offset) beta_c + phase), yaw_k = gamma_k.
    """

    def __init__(self, params: 'GaitParams') -> None:
        n = params.n_joints
        beta_c = params.caterpillar_beta_rad
        self._k_beta = np.arange(n) * beta_c + params.caterpillar_offset * beta_c
        self._zeros = np.zeros(n)

    def waveform(self, phase: float, omega: float, alpha: float, gamma: np.ndarray,
                 rates: Rates) -> Wave:
        """Return (positions, velocities), rad and rad/s, yaw then pitch: new arrays."""
        alpha_rate, gamma_rate = rates
        z = self._zeros
        arg = self._k_beta + phase
        s = np.sin(arg)
        return (np.concatenate((z + gamma, alpha * s)),
                np.concatenate((z + gamma_rate, alpha * omega * np.cos(arg) + alpha_rate * s)))


class Sidewinding:
    """
    Sidewinding: a yaw wave and a pitch wave of the same spatial frequency, offset in phase.

    yaw_k = alpha sin((k - 1) beta_s - phase) + gamma_k
    pitch_k = pitch_amplitude_ratio alpha sin((k - 1) beta_s - phase + sidewinding_phase_offset)
    beta_s = 2 pi sidewinding_kn / n_segments
    (Tesch et al. 2009; Gong et al. 2013, Astley et al. 2015: offset +-pi/2). The pitch wave
    lifts the body where the yaw wave would drag it sideways, so the body lies in contact
    patches that stand still while it moves broadside; the offset's sign (and omega's) set
    the side: both positive, the snake moves to its left. gamma bends the body (conical
    sidewinding, Gong et al. 2013) and turns it.
    """

    def __init__(self, params: 'GaitParams') -> None:
        n = params.n_joints
        self._k_beta = np.arange(n) * params.sidewinding_beta_rad
        self._offset = self._per_joint_offset(params)
        self._ratio = params.pitch_amplitude_ratio

    @staticmethod
    def _per_joint_offset(params: 'GaitParams') -> typing.Any:
        return params.sidewinding_phase_offset_rad

    def waveform(self, phase: float, omega: float, alpha: float, gamma: np.ndarray,
                 rates: Rates) -> Wave:
        """Return (positions, velocities), rad and rad/s, yaw then pitch: new arrays."""
        alpha_rate = rates[0]
        pos, vel, arg = _yaw_wave(self._k_beta, phase, omega, alpha, gamma, rates)
        # The pitch wave scales with alpha: it ramps in with it and follows a live change.
        arg_p = arg + self._offset
        a_p = self._ratio * alpha
        s_p = np.sin(arg_p)
        vel_p = (-a_p * omega) * np.cos(arg_p)
        if alpha_rate:
            vel_p += (self._ratio * alpha_rate) * s_p
        return np.concatenate((pos, a_p * s_p)), np.concatenate((vel, vel_p))


class TurnInPlace(Sidewinding):
    """
    Turning in place: the front half sidewinds to one side, the rear half to the other.

    As Sidewinding, with the pitch wave's phase offset negated on the rear half of the
    joints (k > (n - 1) / 2), so that the halves push their ends in opposite directions and
    the body rotates about its centre; omega sets the rate and, by its sign, the direction
    (omega and the offset positive: counter-clockwise seen from above, as gamma > 0).
    (Astley et al. 2015 turn sidewinders by modulating the vertical wave along the body;
    this is the in-place limit of that idea, our construction.) gamma is not used.
    """

    @staticmethod
    def _per_joint_offset(params: 'GaitParams') -> typing.Any:
        n = params.n_joints
        sign = np.where(np.arange(n) < n / 2.0, 1.0, -1.0)
        return sign * params.sidewinding_phase_offset_rad

    def waveform(self, phase: float, omega: float, alpha: float, gamma: np.ndarray,
                 rates: Rates) -> Wave:
        """Return (positions, velocities), rad and rad/s, yaw then pitch: new arrays."""
        del gamma
        zeros = self._k_beta * 0.0
        return Sidewinding.waveform(self, phase, omega, alpha, zeros, (rates[0], zeros))


class Rolling:
    """
    Rolling about the body's own axis: yaw and pitch in quadrature, the same on every joint.

    yaw_k = alpha sin(phase), pitch_k = alpha cos(phase)
    (Tesch et al. 2009: zero spatial frequency and a pi/2 offset; Gonzalez-Gomez's lateral
    rolling). The body holds a constant-curvature arc whose plane turns about the body's
    axis at omega, so the arc rolls sideways over the ground; positive omega rolls it to the
    snake's left. gamma is not used (a bias would not turn with the roll).
    """

    def __init__(self, params: 'GaitParams') -> None:
        self._ones = np.ones(params.n_joints)

    def waveform(self, phase: float, omega: float, alpha: float, gamma: np.ndarray,
                 rates: Rates) -> Wave:
        """Return (positions, velocities), rad and rad/s, yaw then pitch: new arrays."""
        del gamma
        alpha_rate = rates[0]
        c, s = math.cos(phase), math.sin(phase)
        one = self._ones
        yaw_pos, pitch_pos = alpha * s, alpha * c
        yaw_vel = alpha * omega * c + alpha_rate * s
        pitch_vel = -alpha * omega * s + alpha_rate * c
        return (np.concatenate((one * yaw_pos, one * pitch_pos)),
                np.concatenate((one * yaw_vel, one * pitch_vel)))


register_gait('serpentine', Serpentine, fields=('beta_rad',), head_correction=True)
register_gait('caterpillar', Caterpillar, fields=('caterpillar_beta_rad', 'caterpillar_offset'))
register_gait('sidewinding', Sidewinding,
              fields=('sidewinding_beta_rad', 'pitch_amplitude_ratio',
                      'sidewinding_phase_offset_rad'))
register_gait('rolling', Rolling)
register_gait('turn_in_place', TurnInPlace,
              fields=('sidewinding_beta_rad', 'pitch_amplitude_ratio',
                      'sidewinding_phase_offset_rad'))
