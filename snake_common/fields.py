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
Parameters declared once: dataclass field metadata, and what is derived from it.

Each field of a parameter dataclass states its default, description, unit, range, whether
it is read-only and its choices in one line::

    kn: float = field(1.0, 'body waves along the snake', 'waves', 0.0,
                      dep('n_segments / 2', 32.0), low_open=True)

From that metadata come the validation (validate(), called by __post_init__; the errors
name the field, the value and the allowed range), the ROS ParameterDescriptors
(snake_common.node_support.declare_fields), the README and docs tables
(tools/param_tables.py). Old names are no field's business: snake_common.renamed.

A range end is a number or a dep(): a bound that depends on other fields (kn <= n_segments
/ 2, alpha <= joint_limit_rad). A dep carries the widest value it can take, which is the
static range a ParameterDescriptor holds; the description states the dependent bound.

Pure: no rclpy.
"""

import dataclasses
import functools
import math
import re
import typing

from snake_common.validation import finite, one_of, OutOfRange, range_text

_IDENT = re.compile(r'[A-Za-z_][A-Za-z0-9_]*')

# The `/**` section of config/snake.yaml goes to every node; a node may not use all of it.
SHARED_PARAMETERS = ('n_segments',)


@dataclasses.dataclass(frozen=True)
class Dep:
    """
    A range end that depends on other fields.

    text: how the docs and errors state it ('n_segments / 2'); fn(obj): its value for obj;
    widest: the widest value it can take (the descriptor's static range end).
    """

    text: str
    fn: typing.Callable[[typing.Any], float]
    widest: float

    def uses(self, names: typing.Iterable[str]) -> list[str]:
        """Return the field names among names that text mentions."""
        return [w for w in _IDENT.findall(self.text) if w in names]


def ref(name: str, widest: float) -> Dep:
    """Return a Dep on another field's value (high=ref of 'joint_limit_rad', math.pi)."""
    return Dep(name, lambda obj: getattr(obj, name), widest)


def dep(text: str, widest: float,
        fn: typing.Optional[typing.Callable[[typing.Any], float]] = None) -> Dep:
    """
    Return a Dep stated by a text such as 'n_segments / 2', with its widest value.

    Without fn, text is evaluated as a Python expression over the other fields (names,
    numbers, + - * / and parentheses only).
    """
    if fn is None:
        code = compile(text, text, 'eval')
        fn = functools.partial(_eval_over, code)
    return Dep(text, fn, widest)


def _eval_over(code: typing.Any, obj: typing.Any) -> float:
    names = {n: getattr(obj, n) for n in code.co_names}
    return eval(code, {'__builtins__': {}}, names)


@dataclasses.dataclass(frozen=True)
class Spec:
    """The metadata of one field (see field())."""

    description: str
    unit: str = ''
    low: typing.Any = None
    high: typing.Any = None
    low_open: bool = False
    high_open: bool = False
    read_only: bool = False
    choices: typing.Optional[tuple[typing.Any, ...]] = None
    ros_name: typing.Optional[str] = None
    note: str = ''
    check: bool = True
    min_on: typing.Optional[float] = None

    @property
    def low_value(self) -> typing.Optional[float]:
        """Return the static low end (a Dep's widest), or None."""
        return self.low.widest if isinstance(self.low, Dep) else self.low

    @property
    def high_value(self) -> typing.Optional[float]:
        """Return the static high end (a Dep's widest), or None."""
        return self.high.widest if isinstance(self.high, Dep) else self.high

    @property
    def has_range(self) -> bool:
        """Return True if either end of the range is given."""
        return self.low is not None or self.high is not None

    @property
    def dependent(self) -> bool:
        """Return True if an end of the range depends on other fields."""
        return isinstance(self.low, Dep) or isinstance(self.high, Dep)

    def range_doc(self) -> str:
        """Return the range as the docs state it: '(0, n_segments / 2]', '' if none."""
        if self.choices:
            return ', '.join(str(c) for c in self.choices)
        if not self.has_range:
            return ''
        lo = self.low.text if isinstance(self.low, Dep) else _num(self.low, -math.inf)
        hi = self.high.text if isinstance(self.high, Dep) else _num(self.high, math.inf)
        return f'{"(" if self.low_open else "["}{lo}, {hi}{")" if self.high_open else "]"}'


def _num(x: typing.Optional[float], missing: float) -> str:
    x = missing if x is None else x
    if math.isinf(x):
        return '-inf' if x < 0 else 'inf'
    return f'{x:g}'


def field(default: typing.Any, description: str, unit: str = '', low: typing.Any = None,
          high: typing.Any = None, *, low_open: bool = False, high_open: bool = False,
          read_only: bool = False, choices: typing.Optional[typing.Iterable[typing.Any]] = None,
          ros_name: typing.Optional[str] = None, note: str = '', check: bool = True,
          min_on: typing.Optional[float] = None) -> typing.Any:
    """
    Return a dataclasses.field carrying the parameter's metadata (one line per parameter).

    default: the default (a list or tuple default is stored as a tuple; mutable defaults
    are not allowed). description: what it is, without the unit. unit: 'rad', 'rad/s',
    's', 'Hz', ... ('' for a count, a ratio or a name). low, high: the range ends, numbers
    or dep()/ref() bounds on other fields; low_open / high_open exclude the end. read_only:
    a change needs a restart. choices: the allowed values of a string (or of each entry of
    a list). ros_name: the ROS parameter name when it is not the field name (a dotted group,
    'reconnect.min_backoff_s'). note: appended to the description (and to a range error),
    e.g. '0.0 = derive from kn'. check: False when __post_init__ checks the field itself.
    min_on: for a field where 0 means off, the smallest other value (5e-324 s is no
    timeout).
    """
    if isinstance(default, list):
        default = tuple(default)
    spec = Spec(description, unit, low, high, low_open, high_open, read_only,
                None if choices is None else tuple(choices), ros_name, note, check, min_on)
    return dataclasses.field(default=default, metadata={'spec': spec})


def specs(cls: typing.Any) -> list[tuple[dataclasses.Field[typing.Any], Spec]]:
    """Return [(dataclasses.Field, Spec)] of the fields of cls that carry metadata."""
    return [(f, f.metadata['spec']) for f in dataclasses.fields(cls) if 'spec' in f.metadata]


def spec(cls: typing.Any, name: str) -> Spec:
    """Return the Spec of field name of cls (KeyError if it has none)."""
    for f, s in specs(cls):
        if f.name == name:
            return s
    raise KeyError(name)


def param_name(f: dataclasses.Field[typing.Any]) -> str:
    """Return the ROS parameter name of field f (its ros_name, else its name)."""
    s = f.metadata.get('spec')
    return s.ros_name if s is not None and s.ros_name else f.name


def describe(s: Spec) -> str:
    """Return the description a ParameterDescriptor carries: text, unit, range, note."""
    text = s.description
    if s.unit:
        text += f' [{s.unit}]'
    if s.dependent or (s.has_range and (s.low_open or s.high_open)):
        text += f'; range {s.range_doc()}'
    if s.note:
        text += f'; {s.note}'
    return text


def validate(obj: typing.Any) -> None:
    """
    Check every field of obj that carries metadata; raise ValueError naming the first bad one.

    Static checks first, then the fields whose range depends on others (in an order where
    what they depend on is checked before them). Numbers must be finite and in range;
    ints must be ints (not bools), bools bools, strings one of choices when choices are
    given. Lists become tuples.
    """
    items = [(f, s) for f, s in specs(type(obj)) if s.check]
    names = {f.name for f, _ in items}
    static = [(f, s) for f, s in items if not s.dependent]
    pending = [(f, s) for f, s in items if s.dependent]
    for f, s in static:
        _check(obj, f, s)
    done = {f.name for f, _ in static} | ({f.name for f in dataclasses.fields(obj)} - names)
    while pending:
        for i, (f, s) in enumerate(pending):
            uses = []
            for end in (s.low, s.high):
                if isinstance(end, Dep):
                    uses += end.uses(names)
            if all(u in done or u == f.name for u in uses):
                _check(obj, f, s)
                done.add(f.name)
                del pending[i]
                break
        else:   # a circle of bounds: check them in declaration order
            for f, s in pending:
                _check(obj, f, s)
            pending = []


def _check(obj: typing.Any, f: dataclasses.Field[typing.Any], s: Spec) -> None:
    value = getattr(obj, f.name)
    name = f.name
    kind = f.type if isinstance(f.type, type) else type(f.default)
    if isinstance(value, list):
        value = tuple(value)
        object.__setattr__(obj, name, value)
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f'{name} = {value!r} is not allowed: it must be true or false')
        return
    if kind in (tuple, list):
        if s.choices is not None:
            if isinstance(value, str) or not isinstance(value, tuple) or not value:
                raise ValueError(f'{name} = {value!r} is not allowed: it must be a non-empty '
                                 'list of ' + ', '.join(repr(c) for c in s.choices))
            for v in value:
                one_of(name, v, s.choices)
        return
    if kind is str:
        if s.choices is not None:
            one_of(name, value, s.choices)
        elif not isinstance(value, str):
            raise ValueError(f'{name} = {value!r} is not allowed: it must be a string')
        return
    low, high = _end(obj, s.low, -math.inf), _end(obj, s.high, math.inf)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int) or \
                not (value > low if s.low_open else value >= low) or \
                not (value < high if s.high_open else value <= high):
            raise ValueError(f'{name} = {value!r} is not allowed: it must be an integer in '
                             + range_text(low, high, s.low_open, s.high_open) + _tail(s))
        return
    out = finite(name, value)
    if (out <= low if s.low_open else out < low) or (out >= high if s.high_open else out > high):
        unit = (s.unit + _tail(s)).strip()
        raise OutOfRange(name, value, low, high, s.low_open, s.high_open, unit)
    if s.min_on is not None and out != 0.0 and abs(out) < s.min_on:
        zero = '' if s.low_open and low == 0.0 else '0 (off) or '
        raise ValueError(f'{name} = {value!r} is not allowed: it must be {zero}at least '
                         f'{s.min_on:g} {s.unit}'.rstrip())


def _tail(s: Spec) -> str:
    parts = []
    if s.dependent:
        parts.append(s.range_doc())
    if s.note:
        parts.append(s.note)
    return f' ({"; ".join(parts)})' if parts else ''


def _end(obj: typing.Any, end: typing.Any, missing: float) -> float:
    if end is None:
        return missing
    if isinstance(end, Dep):
        return float(end.fn(obj))
    return end
