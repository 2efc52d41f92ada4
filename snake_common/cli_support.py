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
What every command-line tool shares: argument types, errors in the user's units, exit codes.

Exit status: 0 done, 2 a bad argument (`prog: error: ...` and one `try 'prog --help'` line,
ArgumentParser), 1 a failure at run time (a file that cannot be written, a controller that
does not answer), 130 on Ctrl-C. No traceback reaches the user: run_main turns OSError and
ValueError into one line.
"""

import argparse
import math
import os
import sys

from snake_common.renamed import renamed_message
from snake_common.validation import OutOfRange, range_text


class ArgumentParser(argparse.ArgumentParser):
    """
    argparse's parser whose usage errors are two lines, not the whole usage block.

        snake-sim: error: argument --omega: 'x' is not a number
        try 'snake-sim --help' for the options

    and exit status 2. Its subcommands' parsers are of this class too.
    """

    def error(self, message):
        """Print `prog: error: message` and where the options are; exit with status 2."""
        self.exit(2, f'{self.prog}: error: {message}\n'
                  f"try '{self.prog} --help' for the options\n")


def _finite_number(text, kind):
    """Return text as a finite number of kind, or raise ArgumentTypeError naming the text."""
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'{text!r} must be a finite number')
    return value


def number(low=-math.inf, high=math.inf, unit='', kind=float, low_open=False,
           high_open=False):
    """
    Return an argparse type: a finite number of kind within the range, in the user's units.

    The error names the text typed and the range in unit (argparse adds the option name).
    """
    def parse(text):
        value = _finite_number(text, kind)
        if (value <= low if low_open else value < low) or \
                (value >= high if high_open else value > high):
            raise argparse.ArgumentTypeError(
                f'{text} is not allowed: it must be in '
                + range_text(low, high, low_open, high_open, unit))
        return value
    parse.__name__ = kind.__name__   # argparse names the type in "invalid <type> value"
    return parse


def from_field(cls, name):
    """
    Return add_argument keywords for the dataclass field name of cls: default, type, choices.

    The default, the range and the choices are the field's (snake_common.fields metadata), so
    a command line and the node that has the same setting cannot disagree.
    """
    f = cls.__dataclass_fields__[name]
    spec = f.metadata['spec']
    out = {'default': f.default}
    if spec.choices is not None:
        out['choices'] = spec.choices
    elif type(f.default) in (int, float) and spec.has_range and not spec.dependent:
        out['type'] = number(-math.inf if spec.low is None else spec.low,
                             math.inf if spec.high is None else spec.high, spec.unit,
                             type(f.default), spec.low_open, spec.high_open)
    return out


def positive(kind=float, high=math.inf, unit=''):
    """Return an argparse type for a finite number above 0 (and at most high)."""
    def parse(text):
        value = _finite_number(text, kind)
        if value <= 0:
            raise argparse.ArgumentTypeError(f'{text!r} must be a positive number')
        if value > high:
            raise argparse.ArgumentTypeError(
                f'{text} is not allowed: it must be in ' + range_text(0, high, True, False, unit))
        return value
    parse.__name__ = kind.__name__
    return parse


finite = number()


def parse_args(parser, argv):
    """
    Return parser.parse_args of argv (sys.argv[1:] if None); an old flag is an error.

    An old flag (snake_common.renamed; `--alpha`, `--alpha=41`) that the parser does not have
    exits with argparse's one-line error naming the new one. Arguments after `--` are not
    looked at.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    for arg in argv:
        if arg == '--':
            break
        flag = arg.partition('=')[0]
        if flag.startswith('--') and flag not in parser._option_string_actions:
            problem = renamed_message(flag)
            if problem:
                parser.error(problem)
    return parser.parse_args(joined_values(parser, argv))


def joined_values(parser, argv):
    """
    Return argv with `--opt -inf` written `--opt=-inf` where --opt takes one value.

    argparse reads a token that starts with '-' as an option unless it looks like a plain
    negative number: `--omega -inf` and `--start-offset-s -1e308` were "expected one
    argument". A token that parses as a float is the option's value.
    """
    out = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg == '--':
            out.extend(argv[i:])
            break
        action = parser._option_string_actions.get(arg)
        if action is not None and action.nargs is None and action.option_strings and \
                i + 1 < len(argv) and argv[i + 1].startswith('-') and \
                getattr(action, 'const', None) is None and action.type is not None:
            try:
                float(argv[i + 1])
            except ValueError:
                pass
            else:
                out.append(f'{arg}={argv[i + 1]}')
                i += 2
                continue
        out.append(arg)
        i += 1
    return out


def in_degrees(error, options):
    """
    Return error's message restated in degrees when it is about an option typed in degrees.

    error: a ValueError (an OutOfRange names its field and range in rad); options: {field:
    option name} of the options the user gives in degrees, e.g. {'alpha': '--alpha'}.
    Anything else keeps its message.
    """
    if isinstance(error, OutOfRange) and error.field in options and \
            error.unit.startswith('rad') and not error.unit.startswith('rad/'):
        rest = error.unit[len('rad'):]
        return (f'{options[error.field]} {math.degrees(error.value):.4g} is not allowed: it '
                'must be in ' + range_text(math.degrees(error.low), math.degrees(error.high),
                                           error.low_open, error.high_open, 'deg' + rest))
    return str(error)


def make_dirs(path, option='--out'):
    """Create the folder path (and parents); raise OSError naming option and path if not."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise OSError(f'{option} {path}: is a file, not a folder')
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise OSError(f'{option} {path}: cannot create this folder ({e.strerror or e})'
                      ) from None
    return path


def run_main(prog, body, argv=None):
    """
    Run body(argv) and return its exit status; failures become one line on stderr.

    argparse's usage errors exit 2 as usual; OSError and ValueError at run time print
    `prog: error: ...` and return 1; Ctrl-C returns 130.
    """
    try:
        return body(argv)
    except KeyboardInterrupt:
        sys.stderr.write(f'{prog}: interrupted\n')
        return 130
    except (OSError, ValueError) as e:
        text = str(e) or type(e).__name__
        sys.stderr.write(f'{prog}: error: {text}\n')
        return 1
