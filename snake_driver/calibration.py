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
Servo calibration: joint angle (rad) <-> pulse width (us), per joint (no rclpy, no serial).

pulse_us = neutral_us + direction * us_per_rad * angle_rad, clamped to [min_us, max_us].

A calibration file (YAML, config/calibration/) has a `defaults` mapping that applies to every
joint and a `joints` mapping from joint name to the keys that differ (at least `channel`).
Keys: channel, neutral_us, direction (+1/-1), us_per_rad, or instead of us_per_rad and
direction the pair pulse_at_plus_90_us / pulse_at_minus_90_us, min_us, max_us,
servo_max_speed_rad_s. See docs/driver.md for a calibration walk-through.
"""

import dataclasses
import math
import typing

from snake_common.renamed import renamed_message
from snake_common.resources import config_path
from snake_common.validation import in_range, one_of

JOINT_KEYS = ('channel', 'neutral_us', 'direction', 'us_per_rad', 'pulse_at_plus_90_us',
              'pulse_at_minus_90_us', 'min_us', 'max_us', 'servo_max_speed_rad_s')
TOP_KEYS = ('description', 'defaults', 'joints')
# Old keys of a joint (snake_common.renamed has the new names): refused, naming the new one.
OLD_KEYS = ('max_speed_rad_s',)
SEED_CALIBRATION = 'seed_robot.yaml'


class CalibrationError(ValueError):
    """A calibration that cannot be used; the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class JointCalibration:
    """
    One joint's servo: where it is wired and how its angle maps to a pulse width.

    Fields: name (joint name), channel (controller channel or servo ID), neutral_us (pulse
    at angle 0, us), direction (+1 or -1), us_per_rad (> 0), min_us < max_us (pulse limits,
    us; neutral must lie within), servo_max_speed_rad_s (the servo's top speed, rad/s).
    Raises ValueError naming joints.<name>.<field> when a value is out of range.
    """

    name: str
    channel: int
    neutral_us: float = 1500.0
    direction: int = 1
    us_per_rad: float = 180.0 / math.pi * 10.0
    min_us: float = 600.0
    max_us: float = 2400.0
    servo_max_speed_rad_s: float = 6.0

    def __post_init__(self) -> None:
        key = f'joints.{self.name}'
        for field in JOINT_KEYS:
            if hasattr(self, field):
                check_value_type(f'{key}.{field}', field, getattr(self, field))
        if isinstance(self.channel, bool) or not isinstance(self.channel, int) or \
                self.channel < 0:
            raise ValueError(f'{key}.channel = {self.channel!r} is not allowed: it must be an '
                             'integer >= 0')
        one_of(f'{key}.direction', self.direction, (1, -1))
        in_range(f'{key}.us_per_rad', self.us_per_rad, 0.0, 10000.0, low_open=True,
                 unit='us/rad')
        in_range(f'{key}.min_us', self.min_us, 0.0, 10000.0, unit='us')
        in_range(f'{key}.max_us', self.max_us, 0.0, 10000.0, unit='us')
        if not self.min_us < self.max_us:
            raise ValueError(f'{key}: min_us = {self.min_us:g} and max_us = {self.max_us:g} '
                             'are inverted or equal: min_us must be below max_us')
        in_range(f'{key}.neutral_us', self.neutral_us, self.min_us, self.max_us, unit='us '
                 '(between min_us and max_us)')
        in_range(f'{key}.servo_max_speed_rad_s', self.servo_max_speed_rad_s, 0.0, 100.0,
                 low_open=True,
                 unit='rad/s')

    @property
    def max_speed_us_s(self) -> float:
        """Return the servo's top speed in pulse width per second, us/s."""
        return self.servo_max_speed_rad_s * self.us_per_rad

    def pulse_us(self, angle_rad: float) -> float:
        """Return the pulse width (us) for a joint angle (rad), clamped to the pulse limits."""
        pulse = self.neutral_us + self.direction * self.us_per_rad * angle_rad
        return min(max(pulse, self.min_us), self.max_us)

    def angle_rad(self, pulse_us: float) -> float:
        """Return the joint angle (rad) for a pulse width (us); the inverse of pulse_us."""
        return (pulse_us - self.neutral_us) / (self.direction * self.us_per_rad)

    def angle_limits_rad(self) -> tuple[float, float]:
        """Return (lowest, highest) joint angle the pulse limits allow, rad."""
        a, b = self.angle_rad(self.min_us), self.angle_rad(self.max_us)
        return (min(a, b), max(a, b))


@dataclasses.dataclass(frozen=True)
class Calibration:
    """All joints of a robot, in the canonical joint order; channels are unique."""

    joints: tuple[JointCalibration, ...]
    source: str = ''

    def __post_init__(self) -> None:
        seen: dict[int, str] = {}
        for j in self.joints:
            if j.channel in seen:
                raise ValueError(f'joints.{j.name}.channel = {j.channel} is also the channel of '
                                 f'{seen[j.channel]}: two joints on one channel')
            seen[j.channel] = j.name

    @property
    def names(self) -> list[str]:
        """Return the joint names, in order."""
        return [j.name for j in self.joints]

    @property
    def channels(self) -> list[int]:
        """Return the channels, in joint order."""
        return [j.channel for j in self.joints]

    def neutral_pulses(self) -> list[float]:
        """Return every joint's neutral pulse (us), in joint order."""
        return [j.neutral_us for j in self.joints]

    def pulse_limits_us(self) -> list[tuple[float, float]]:
        """Return every joint's (min_us, max_us), in joint order."""
        return [(j.min_us, j.max_us) for j in self.joints]

    def max_speeds_us_s(self) -> list[float]:
        """Return every servo's top speed in us/s, in joint order."""
        return [j.max_speed_us_s for j in self.joints]

    def index(self) -> dict[str, int]:
        """Return {joint name: position in joint order}."""
        return {j.name: i for i, j in enumerate(self.joints)}


def _joint_from(name: str, merged: dict[str, typing.Any],
                explicit: dict[str, typing.Any]) -> JointCalibration:
    """Build one JointCalibration from merged defaults + joint keys (explicit = joint keys)."""
    key = f'joints.{name}'
    pair = ('pulse_at_plus_90_us' in merged, 'pulse_at_minus_90_us' in merged)
    kwargs: dict[str, typing.Any] = {'name': name}
    if 'channel' not in merged:
        raise ValueError(f'{key}.channel is missing: every joint needs its channel')
    kwargs['channel'] = merged['channel']
    for field in ('neutral_us', 'min_us', 'max_us', 'servo_max_speed_rad_s'):
        if field in merged:
            kwargs[field] = merged[field]
    if any(pair):
        if not all(pair):
            missing = 'pulse_at_minus_90_us' if pair[0] else 'pulse_at_plus_90_us'
            raise ValueError(f'{key}.{missing} is missing: give both pulse_at_plus_90_us and '
                             'pulse_at_minus_90_us, or us_per_rad and direction')
        clash = [k for k in ('us_per_rad', 'direction') if k in explicit]
        if clash:
            raise ValueError(f'{key}.{clash[0]} clashes with pulse_at_plus_90_us / '
                             'pulse_at_minus_90_us: give one form, not both')
        plus = in_range(f'{key}.pulse_at_plus_90_us', merged['pulse_at_plus_90_us'],
                        0.0, 10000.0, unit='us')
        minus = in_range(f'{key}.pulse_at_minus_90_us', merged['pulse_at_minus_90_us'],
                         0.0, 10000.0, unit='us')
        if plus == minus:
            raise ValueError(f'{key}: pulse_at_plus_90_us = pulse_at_minus_90_us = {plus:g}: '
                             'they must differ')
        kwargs['us_per_rad'] = abs(plus - minus) / math.pi
        kwargs['direction'] = 1 if plus > minus else -1
        if 'neutral_us' not in explicit:
            kwargs['neutral_us'] = 0.5 * (plus + minus)
    else:
        for field in ('us_per_rad', 'direction'):
            if field in merged:
                kwargs[field] = merged[field]
    for field in ('neutral_us', 'us_per_rad', 'min_us', 'max_us', 'servo_max_speed_rad_s'):
        if field in kwargs and not isinstance(kwargs[field], bool) and \
                isinstance(kwargs[field], int):
            kwargs[field] = float(kwargs[field])
    return JointCalibration(**kwargs)


def check_value_type(where: str, field: str, value: object) -> None:
    """
    Raise ValueError naming where unless value is a number of the kind field takes.

    channel is an integer; every other key a number (int or float). A quoted
    "6.0" or "1500" is a string in YAML, and is refused here instead of failing later.
    """
    kinds = int if field == 'channel' else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds):
        kind = 'an integer' if field == 'channel' else 'a number'
        hint = ' (YAML read it as text: write a plain number, e.g. 6.0, without quotes)' \
            if isinstance(value, str) else ''
        raise ValueError(f'{where} = {value!r} is not allowed: it must be {kind}, not '
                         f'{type(value).__name__}{hint}')


def _check_types(where: str, mapping: dict[str, typing.Any]) -> None:
    for k, v in mapping.items():
        if k in JOINT_KEYS:
            check_value_type(f'{where}.{k}', k, v)


def _check_keys(where: str, mapping: object, allowed: typing.Collection[str]) -> None:
    if not isinstance(mapping, dict):
        raise ValueError(f'{where} must be a mapping of keys to values, not '
                         f'{type(mapping).__name__}')
    for k in mapping:
        if k not in allowed:
            raise ValueError(f'{where}.{k} is not a known key: allowed keys are '
                             + ', '.join(allowed))


def _renamed(source: str, where: str, mapping: typing.Any) -> typing.Any:
    """Return mapping; an old key (snake_common.renamed) raises CalibrationError naming the new."""
    if isinstance(mapping, dict):
        for k in mapping:
            if k in OLD_KEYS:
                raise CalibrationError(renamed_message(k, f'{source}: {where}.'))
    return mapping


def parse_calibration(data: typing.Any, joint_names: typing.Sequence[str],
                      source: str = '<calibration>') -> Calibration:
    """
    Build a Calibration from a parsed YAML mapping, for exactly the joints joint_names.

    Raises CalibrationError naming source and the offending key: unknown keys, a joint
    missing or not in joint_names, two joints on one channel, inverted limits, values out
    of range.
    """
    try:
        if data is None:
            raise ValueError('the file is empty: it needs a joints mapping')
        _check_keys('calibration', data, TOP_KEYS)
        defaults = _renamed(source, 'defaults', data.get('defaults', {}) or {})
        _check_keys('defaults', defaults, tuple(k for k in JOINT_KEYS if k != 'channel'))
        _check_types('defaults', defaults)
        joints = data.get('joints')
        if not joints:
            raise ValueError('joints is missing or empty: it must map every joint name to its '
                             'channel')
        _check_keys('joints', joints, tuple(joint_names))
        out = []
        for name in joint_names:
            if name not in joints:
                raise ValueError(f'joints.{name} is missing: a {len(joint_names) // 2 + 1}-'
                                 f'segment snake needs all of {joint_names[0]} .. '
                                 f'{joint_names[-1]}')
            explicit = _renamed(source, f'joints.{name}', joints[name] or {})
            _check_keys(f'joints.{name}', explicit, JOINT_KEYS)
            _check_types(f'joints.{name}', explicit)
            merged = dict(defaults)
            if any(k in explicit for k in ('pulse_at_plus_90_us', 'pulse_at_minus_90_us')):
                merged.pop('us_per_rad', None)
                merged.pop('direction', None)
            elif any(k in explicit for k in ('us_per_rad', 'direction')):
                merged.pop('pulse_at_plus_90_us', None)
                merged.pop('pulse_at_minus_90_us', None)
            merged.update(explicit)
            out.append(_joint_from(name, merged, explicit))
        return Calibration(tuple(out), source)
    except CalibrationError:
        raise
    except ValueError as e:
        raise CalibrationError(f'{source}: {e}') from None


def load_calibration(path: str, joint_names: typing.Iterable[str]) -> Calibration:
    """
    Read a calibration YAML file for the joints joint_names; see parse_calibration.

    Raises CalibrationError if the file is missing, is not valid YAML, or is not usable.
    """
    import yaml
    try:
        with open(path, encoding='utf-8') as f:
            data = yaml.safe_load(f)
    except OSError as e:
        raise CalibrationError(f'calibration_file = {str(path)!r} cannot be read: '
                               f'{e.strerror}') from None
    except yaml.YAMLError as e:
        raise CalibrationError(f'calibration_file = {str(path)!r} is not valid YAML: '
                               f'{e}') from None
    return parse_calibration(data, list(joint_names), str(path))


def check_fits_protocol(calibration: Calibration, channel_range: tuple[int, int],
                        pulse_range_us: tuple[float, float], protocol_name: str) -> None:
    """Raise CalibrationError if a channel or pulse limit is outside what the protocol takes."""
    lo_ch, hi_ch = channel_range
    lo_us, hi_us = pulse_range_us
    for j in calibration.joints:
        where = f'{calibration.source}: joints.{j.name}'
        if not lo_ch <= j.channel <= hi_ch:
            raise CalibrationError(f'{where}.channel = {j.channel} is not allowed: protocol '
                                   f'{protocol_name} has channels {lo_ch} .. {hi_ch}')
        for field in ('min_us', 'max_us'):
            v = getattr(j, field)
            if not lo_us <= v <= hi_us:
                raise CalibrationError(f'{where}.{field} = {v:g} is not allowed: protocol '
                                       f'{protocol_name} takes pulses in [{lo_us:g}, '
                                       f'{hi_us:g}] us')


def default_calibration_path(name: str = SEED_CALIBRATION) -> str:
    """
    Return the path of the packaged calibration config/calibration/<name>.

    Found by snake_common.resources.config_path (installed share directory, else the source
    tree); raises CalibrationError naming the places looked in when neither has it.
    """
    try:
        return config_path(f'calibration/{name}')
    except FileNotFoundError as e:
        raise CalibrationError(str(e)) from None
