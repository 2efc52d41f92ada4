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

"""Checks that raise ValueError messages naming the field, the value and the allowed range."""

import math
import typing

T = typing.TypeVar('T')


def finite(field: str, value: typing.Any) -> float:
    """Return value as a float if it is a finite real number, else raise ValueError."""
    if isinstance(value, bool):
        raise ValueError(f'{field} = {value!r} is not allowed: it must be a finite number')
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{field} = {value!r} is not allowed: it must be a finite number'
                         ) from None
    if not math.isfinite(out):
        raise ValueError(f'{field} = {value!r} is not allowed: it must be a finite number')
    return out


class OutOfRange(ValueError):
    """
    A finite value outside its range; str() is the message, the fields say what and where.

    field, value, low, high, low_open, high_open, unit: as given to in_range, so a caller
    can restate the error in the units its user typed (a CLI taking degrees).
    """

    def __init__(self, field: str, value: float, low: float, high: float, low_open: bool,
                 high_open: bool, unit: str) -> None:
        self.field, self.value, self.low, self.high = field, value, low, high
        self.low_open, self.high_open, self.unit = low_open, high_open, unit
        super().__init__(f'{field} = {value!r} is not allowed: it must be in '
                         + range_text(low, high, low_open, high_open, unit))


def range_text(low: float, high: float, low_open: bool = False, high_open: bool = False,
               unit: str = '') -> str:
    """Return '[low, high] unit' (with ( or ) for an open end), numbers in %g."""
    lo = '(' if low_open else '['
    hi = ')' if high_open else ']'
    suffix = f' {unit}' if unit else ''
    return f'{lo}{_fmt(low)}, {_fmt(high)}{hi}{suffix}'


def in_range(field: str, value: typing.Any, low: float = -math.inf, high: float = math.inf, *,
             low_open: bool = False, high_open: bool = False, unit: str = '') -> float:
    """Return value as a float if it is finite and within the range, else raise OutOfRange."""
    out = finite(field, value)
    bad_low = out <= low if low_open else out < low
    bad_high = out >= high if high_open else out > high
    if bad_low or bad_high:
        raise OutOfRange(field, value, low, high, low_open, high_open, unit)
    return out


def one_of(field: str, value: T, allowed: typing.Iterable[object]) -> T:
    """Return value if it is one of allowed, else raise ValueError listing the choices."""
    if value not in allowed:
        raise ValueError(f'{field} = {value!r} is not allowed: it must be one of '
                         + ', '.join(repr(a) for a in allowed))
    return value


def _fmt(x: float) -> str:
    if math.isinf(x):
        return '-inf' if x < 0 else 'inf'
    return f'{x:g}'
