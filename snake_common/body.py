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
The snake's body, stated once: the fields the URDF, the simulation and the nodes share.

BodyGeometry holds the segment count, the segment boxes and spacing, the joint limit and the
servo limits, each with its default, unit and range (snake_common.fields). The URDF builder
(snake_description.urdf.build_urdf) checks its arguments against it; SimParams, GaitParams
and DriverSettings take these fields from it (body_field) instead of stating them again.
"""

import dataclasses
import math
import typing

from snake_common.fields import field, ref, validate
from snake_common.joints import DEFAULT_N_SEGMENTS


@dataclasses.dataclass(frozen=True)
class BodyGeometry:
    """The body's dimensions and its servos' limits (SI units; ValueError names a field)."""

    n_segments: int = field(DEFAULT_N_SEGMENTS, 'number of rigid segments (joints = '
                            'n_segments - 1 per axis)', '', 2, 64, read_only=True)
    spacing_m: float = field(0.11, 'joint spacing', 'm', 0.01, 10.0, read_only=True)
    segment_length_m: float = field(0.10, 'length of a segment box', 'm', 0.0,
                                    ref('spacing_m', 10.0), low_open=True, read_only=True)
    segment_width_m: float = field(0.06, 'width of a segment box', 'm', 0.0, 10.0,
                                   low_open=True, read_only=True)
    segment_height_m: float = field(0.05, 'height of a segment box', 'm', 0.0, 10.0,
                                    low_open=True, read_only=True)
    segment_mass_kg: float = field(0.2, 'mass of a segment', 'kg', 0.001, 100.0,
                                   read_only=True)
    joint_limit_rad: float = field(math.pi / 2.0, 'joint limit, +-, both axes', 'rad', 0.0,
                                   math.pi, low_open=True, read_only=True)
    servo_max_speed_rad_s: float = field(6.0, 'servo speed limit', 'rad/s', 0.0, 100.0,
                                         low_open=True, read_only=True)
    servo_max_torque_n_m: float = field(1.0, 'servo torque limit', 'N m', 0.0, 1000.0,
                                        low_open=True, read_only=True)

    def __post_init__(self) -> None:
        validate(self)


def body_field(name: str, description: str | None = None) -> typing.Any:
    """
    Return a dataclass field with BodyGeometry's default, unit and range for name.

    description replaces the field's description where another class uses it in its own
    sense (the gait's n_segments is the same number, said for the gait).
    """
    f = BodyGeometry.__dataclass_fields__[name]
    metadata = dict(f.metadata)
    if description is not None:
        metadata['spec'] = dataclasses.replace(metadata['spec'], description=description)
    return dataclasses.field(default=f.default, metadata=metadata)


def body_values(obj: typing.Any) -> dict[str, typing.Any]:
    """Return {field: value} of BodyGeometry's fields read from obj (a SimParams, ...)."""
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(BodyGeometry)}
