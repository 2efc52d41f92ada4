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
What every snake_robot node shares: parameters from field metadata and main() around spin().

This module imports rclpy; the pure cores never import it. check_params_file is pure.
"""

import difflib
import re
import signal
import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerOptions
from snake_gait.fields import describe, param_name, specs
from snake_gait.renamed import RENAMED, renamed_message
import yaml

RCLError = _rclpy.RCLError
UnknownROSArgsError = _rclpy.UnknownROSArgsError
# Longest wait of the spin loop before it looks at the stop flag, s.
SPIN_PERIOD_S = 0.1
# The `/**` section of config/snake.yaml goes to every node; a node may not use all of it.
SHARED_PARAMETERS = ('n_segments',)


def field_descriptor(name, spec, value, dynamic_typing=False):
    """
    Return the ParameterDescriptor of a dataclass field from its metadata (snake_gait.fields).

    The description carries the unit, the dependent bound and the note; the range is the
    static one (a dependent end at its widest), set only where both ends are numbers.
    """
    d = ParameterDescriptor(name=name, description=describe(spec), read_only=spec.read_only,
                            dynamic_typing=dynamic_typing)
    low, high = spec.low_value, spec.high_value
    if low is None or high is None or isinstance(value, (str, list, tuple)) or \
            isinstance(value, bool):
        return d
    if isinstance(value, int):
        d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    else:
        d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                     to_value=float(high), step=0.0)]
    return d


class FieldParameters:
    """
    A node's parameters declared from parameter dataclasses.

    declare(cls) declares every field of cls that carries metadata, with its descriptor. An
    old name (snake_gait.renamed) given in a params file or with -p is refused: declare
    raises ValueError naming the new one (run_node prints it as the one fatal line).
    """

    def __init__(self, node):
        self._node = node

    def declare(self, cls, values=None, only=None, skip=(), dynamic_typing=()):
        """Declare the fields of cls (values: {field name: default} overriding cls's)."""
        node = self._node
        overrides = node._parameter_overrides
        values = values or {}
        for f, s in specs(cls):
            if f.name in skip or (only is not None and f.name not in only):
                continue
            name = param_name(f)
            for old in overrides:
                if RENAMED.get(old, '').split(' ')[0] == name:
                    raise ValueError(renamed_message(old, 'parameter '))
            value = values.get(f.name, f.default)
            value = list(value) if isinstance(value, tuple) else value
            node.declare_parameter(name, value, field_descriptor(
                name, s, value, dynamic_typing=f.name in dynamic_typing))

    def values(self, cls):
        """Return {field name: current parameter value} for the fields of cls."""
        return {f.name: self._node.get_parameter(param_name(f)).value for f, _ in specs(cls)
                if self._node.has_parameter(param_name(f))}


def _params_files(args):
    """Return the --params-file paths among the ROS arguments of args (sys.argv if None)."""
    argv = sys.argv[1:] if args is None else list(args)
    paths = []
    in_ros = False
    for i, a in enumerate(argv):
        if a == '--ros-args':
            in_ros = True
        elif a == '--':
            in_ros = False
        elif in_ros and a == '--params-file' and i + 1 < len(argv):
            paths.append(argv[i + 1])
    return paths


def check_params_file(path):
    """
    Return None if path is a readable YAML file, else one line that says what is wrong.

    Pure (no rclpy): what rcl would refuse later with a long RCLError, said in a line the
    user can act on (the path, and the line and column of a syntax error).
    """
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        return f'params file {path}: cannot read it ({e.strerror or e})'
    try:
        yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(e, 'problem', None) or str(e).splitlines()[0]
        return f'params file {path}: YAML syntax error{where}: {problem}'
    return None


def _rcl_error_line(error):
    """Return the first sentence of an RCLError text without rcl's source locations."""
    text = ' '.join(str(error).split())
    text = re.sub(r',? at /\S+:\d+', '', text)
    return text.replace('failed to initialize rcl: ', '')


def unknown_parameters(node, shared=SHARED_PARAMETERS):
    """
    Return the names given to node (params file, -p) that it did not declare, sorted.

    shared: names of the `/**` section every snake_robot node is given, not an error for
    a node that does not use them.
    """
    given = getattr(node, '_parameter_overrides', {}) or {}
    return sorted(name for name in given if not node.has_parameter(name) and
                  name not in shared)


def warn_unknown_parameters(node):
    """Log one warning naming the parameters node was given but does not have, if any."""
    unknown = unknown_parameters(node)
    if not unknown:
        return
    known = [n for n in node._parameters if n != 'start_type_description_service']
    hints = []
    for name in unknown:
        close = difflib.get_close_matches(name, known, n=1)
        hints.append(f'{name} (did you mean {close[0]}?)' if close else name)
    node.get_logger().warning(
        f'unknown parameter{"s" if len(unknown) > 1 else ""} ignored: {", ".join(hints)}; '
        f'{node.get_name()} does not declare '
        f'{"them" if len(unknown) > 1 else "it"} (`ros2 param list` shows what it has)')


class _Stop:
    """
    SIGINT / SIGTERM set a flag that the spin loop checks: no exception in a callback.

    After the first one SIGINT is ignored: Ctrl-C of a launch delivers it twice (the
    terminal's to the process group, then launch's own), and the second must neither
    interrupt the shutdown nor, once Python restores its default handlers while exiting,
    kill the process with exit code -2. SIGTERM keeps stopping it (launch's escalation).
    """

    def __init__(self):
        self.signal = None
        self._old = {}

    def install(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)

    def _handle(self, signum, _frame):
        if self.signal is not None and signum == signal.SIGTERM:
            raise SystemExit(1)   # a SIGTERM after a signal: stop waiting for the shutdown
        self.signal = signum
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    def restore(self):
        """Put the previous handlers back, unless a signal came (then the process ends)."""
        if self.signal is None:
            for sig, old in self._old.items():
                signal.signal(sig, old)
        self._old = {}


def run_node(make_node, name, args=None, failure='invalid parameters'):
    """
    Init rclpy, build the node with make_node(), spin it until Ctrl-C or shutdown; return 0.

    Errors at start-up are one line and exit code 1, never a traceback: a params file that
    is missing or not YAML (checked before rclpy.init, which would raise an RCLError), any
    other argument rcl refuses, and a node that refuses its parameters or configuration
    (ValueError or an rclpy ParameterException, whose message names the parameter; logged
    as one fatal line prefixed with failure, as ros2/demos and joy_teleop do). A parameter
    in a params file or -p that the node does not declare is named in one warning.

    Ctrl-C (SIGINT) and SIGTERM only set a flag: the spin loop ends, the node is destroyed
    while its context is still valid (the driver eases to neutral), rclpy is shut down, and
    main returns 0. rclpy's own signal handler is not installed: it shuts the context down
    from a signal thread while callbacks still run, which killed nodes with "publisher's
    context is invalid" or "failed to initialize wait set" on Ctrl-C of a launch.
    """
    stop = _Stop()
    stop.install()
    try:
        for path in _params_files(args):
            problem = check_params_file(path)
            if problem:
                _fatal(name, problem)
                return 1
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except (RCLError, UnknownROSArgsError) as e:
            prefix = 'unknown ROS arguments ' if isinstance(e, UnknownROSArgsError) else ''
            _fatal(name, f'cannot start: {prefix}{_rcl_error_line(e)}')
            return 1
        executor = SingleThreadedExecutor()
        node = None
        try:
            try:
                node = make_node()
            except (ValueError, ParameterException) as e:
                rclpy.logging.get_logger(name).fatal(f'{failure}: {e}')
                return 1
            warn_unknown_parameters(node)
            executor.add_node(node)
            while stop.signal is None and rclpy.ok():
                executor.spin_once(timeout_sec=SPIN_PERIOD_S)
        except ExternalShutdownException:
            pass
        finally:
            if node is not None:
                executor.remove_node(node)
                node.destroy_node()
            executor.shutdown()
            rclpy.try_shutdown()
        return 0
    finally:
        stop.restore()


def _fatal(name, text):
    print(f'[FATAL] [{name}]: {text}', file=sys.stderr, flush=True)
