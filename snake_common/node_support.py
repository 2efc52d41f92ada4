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

import copy
import difflib
import math
import os
import re
import signal
import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType, SetParametersResult
import rclpy
import rclpy.clock
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
import rclpy.utilities
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_node_name import validate_node_name
from rclpy.validate_topic_name import validate_topic_name
from snake_common.fields import describe, param_name, SHARED_PARAMETERS, specs
from snake_common.renamed import RENAMED, renamed_message
import yaml

RCLError = _rclpy.RCLError
UnknownROSArgsError = _rclpy.UnknownROSArgsError
# Longest wait of the spin loop before it looks at the stop flag, s.
SPIN_PERIOD_S = 0.1


def field_descriptor(name, spec, value, dynamic_typing=False):
    """
    Return the ParameterDescriptor of a dataclass field from its metadata (snake_common.fields).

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
    old name (snake_common.renamed) given in a params file or with -p is refused: declare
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

    def values(self, cls, given=None):
        """
        Return {field name: parameter value} for the fields of cls.

        given: {parameter name: value} of a candidate set, in place of the current values.
        """
        given = given or {}
        node = self._node
        return {f.name: given[param_name(f)] if param_name(f) in given
                else node.get_parameter(param_name(f)).value
                for f, _ in specs(cls) if node.has_parameter(param_name(f))}


class ParameterFlow:
    """
    The one parameter-set flow of every snake_robot node: check the candidate, then apply.

    A set request (a list of parameters, from `ros2 param set`, a params file or the
    SetParameters service) is first mapped (the node's pre hook, if any), then checked by
    build(candidate): candidate is {parameter name: value} of every parameter with the set's
    values in place, and build returns the node's settings built from it, raising for
    anything wrong (a ValueError naming the parameter; every value that names a file, a
    topic or a node is checked there too: check_topic, check_node, check_file). A set that
    build refuses is refused with its reason (one line) and the node keeps the old values.
    An accepted one is applied by apply(settings, names): an exception there cannot kill the
    node either; it is logged as one error line.
    """

    def __init__(self, node, fields, build, apply, pre=None):
        """Register build and apply as the parameter callbacks of node (fields: its fields)."""
        self._node = node
        self._build = build
        self._apply = apply
        self._pending = None
        if pre is not None:
            node.add_pre_set_parameters_callback(pre)
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._post)

    def candidate(self, params=()):
        """Return {parameter name: value} of every parameter, params' values in place."""
        node = self._node
        values = {name: p.value for name, p in node._parameters.items()}
        values.update({p.name: p.value for p in params})
        return values

    def _check(self, params):
        for p in params:
            if p.type_ == ParameterType.PARAMETER_NOT_SET:
                return SetParametersResult(successful=False,
                                           reason=f'{p.name} cannot be unset')
        try:
            self._pending = self._build(self.candidate(params))
        except Exception as e:  # noqa: B902 - any problem refuses the set, with its reason
            self._pending = None
            return SetParametersResult(successful=False, reason=one_line(e))
        return SetParametersResult(successful=True)

    def _post(self, params):
        settings, self._pending = self._pending, None
        try:
            self._apply(settings, {p.name for p in params})
        except Exception as e:  # noqa: B902 - an accepted set never kills the node
            names = ', '.join(sorted(p.name for p in params))
            self._node.get_logger().error(f'parameters {names} set but not applied: '
                                          f'{one_line(e)}')


class OutputCheck:
    """
    The check every output passes at a node's boundary: a non-finite value is never sent.

    finite(topic, names, *arrays) returns True when every value is finite; otherwise the
    message is dropped by the caller, and one warning per topic and period_s says what was
    dropped (the first non-finite fields) and how many messages were since the last one.
    """

    def __init__(self, node, period_s=5.0):
        """Report through node's logger, at most once per topic every period_s (steady)."""
        self._node = node
        self._period_ns = int(period_s * 1e9)
        self._clock = rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME)
        self._last = {}
        self.dropped = {}       # topic -> messages dropped

    def finite(self, topic, names, *arrays):
        """Return True if every value of arrays is finite; else count and report the drop."""
        bad = []
        for values in arrays:
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    bad.append(f'{names[i] if i < len(names) else i} = {v!r}')
        if not bad:
            return True
        self.dropped[topic] = self.dropped.get(topic, 0) + 1
        now = self._clock.now().nanoseconds
        last = self._last.get(topic)
        if last is None or now - last >= self._period_ns:
            self._last[topic] = now
            self._node.get_logger().warning(
                f'{topic} not published: non-finite {", ".join(bad[:3])}'
                f'{" ..." if len(bad) > 3 else ""} ({self.dropped[topic]} dropped so far)')
        return False


def guard_lifecycle_transitions(node):
    """
    Make a lifecycle node refuse an invalid ChangeState request instead of dying of it.

    rclpy's change_state service raises RCLError for a transition that is not valid from
    the current state (`{transition: {id: 3}}` while active), which ends the node's spin.
    The request is checked against the current state's transitions first: an invalid one
    is answered success = false with one warning naming it and the valid ones, and the
    node stays where it is.
    """
    service = getattr(node, '_service_change_state', None)
    if service is None:
        return
    inner = service.callback
    machine = node._state_machine

    def change_state(request, response):
        available = {t[0]: t[1] for t in machine.available_transitions}
        tid = request.transition.id
        if request.transition.label:
            try:
                tid = machine.get_transition_by_label(request.transition.label)
            except RCLError:
                tid = None
        if tid not in available:
            state = machine.current_state[1]
            asked = request.transition.label or tid
            node.get_logger().warning(
                f'lifecycle transition {asked!r} refused: not valid from state {state!r} '
                '(valid: ' + ', '.join(f'{i} {n}' for i, n in sorted(available.items())) + ')')
            response.success = False
            return response
        try:
            return inner(request, response)
        except RCLError as e:
            node.get_logger().warning(f'lifecycle transition {tid} refused: {one_line(e)}')
            response.success = False
            return response
    service.callback = change_state


def one_line(error):
    """Return an exception's message as one line (rclpy's name errors are three)."""
    if isinstance(error, NameValidationException):
        text = str(error).splitlines()[0].rstrip(':')
    else:
        text = ' '.join(str(error).split())
    if not text:
        text = type(error).__name__
    return text


def check_topic(node, name, value, allow_empty=True):
    """
    Return value if it is a valid topic name for node, else raise ValueError naming name.

    rclpy's own validators: the name as given (relative, ~ and {node} allowed), then its
    expansion and remapping in node's namespace as a full name.
    """
    if not isinstance(value, str):
        raise ValueError(f'{name} = {value!r} is not allowed: it must be a topic name')
    if allow_empty and not value.strip():
        return value
    try:
        validate_topic_name(value.strip())
        validate_full_topic_name(node.resolve_topic_name(value.strip()))
    except (NameValidationException, RCLError, ValueError) as e:
        raise ValueError(f'{name} = {value!r} is not a valid topic name: {one_line(e)}'
                         ) from None
    return value


def check_node(name, value):
    """
    Return value if it names a node ('gait_node', 'ns/gait_node', '/ns/gait_node'), else raise.

    The last part must be a valid node name, the whole a valid service prefix (its
    parameter services are called through it).
    """
    if not isinstance(value, str) or not value.strip('/'):
        raise ValueError(f'{name} = {value!r} is not allowed: it must be a node name')
    try:
        validate_node_name(value.rstrip('/').rsplit('/', 1)[-1])
        validate_topic_name(value.rstrip('/') + '/get_parameters', is_service=True)
    except (NameValidationException, RCLError) as e:
        raise ValueError(f'{name} = {value!r} is not a valid node name: {one_line(e)}'
                         ) from None
    return value


def check_file(name, path, parse=None, yaml_file=True):
    """
    Return what parse(path) returns once path is a readable file (UTF-8 YAML if yaml_file).

    Every problem (no such file, a directory, not UTF-8, a YAML error, parse's own
    ValueError) is one ValueError naming the parameter and the file. path '' is not
    checked (None is returned): the packaged default is used.
    """
    if not isinstance(path, str):
        raise ValueError(f'{name} = {path!r} is not allowed: it must be a file name')
    if not path:
        return None
    problem = check_text_file(path, yaml_file)
    if problem:
        raise ValueError(f'{name} = {path!r}: {problem}')
    if parse is None:
        return None
    try:
        return parse(path)
    except ValueError as e:
        text = one_line(e)
        raise ValueError(f'{name}: {text}' if path in text else f'{name} = {path!r}: {text}'
                         ) from None
    except (OSError, UnicodeError, yaml.YAMLError, TypeError, KeyError) as e:
        raise ValueError(f'{name} = {path!r}: {one_line(e)}') from None


def check_text_file(path, yaml_file=True):
    """Return None if path is a readable UTF-8 (YAML) file, else what is wrong (one line)."""
    try:
        with open(os.path.expanduser(path), 'rb') as f:
            data = f.read()
    except FileNotFoundError:
        return 'cannot read it: no such file'
    except IsADirectoryError:
        return 'cannot read it: a directory, not a file'
    except OSError as e:
        return f'cannot read it ({e.strerror or e})'
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as e:
        return f'not a UTF-8 text file (byte {e.start}: {data[e.start:e.start + 1]!r})'
    if yaml_file:
        try:
            yaml.safe_load(text)
        except yaml.YAMLError as e:
            mark = getattr(e, 'problem_mark', None)
            where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
            problem = getattr(e, 'problem', None) or str(e).splitlines()[0]
            return f'YAML syntax error{where}: {problem}'
    return None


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
    problem = check_text_file(path)
    return f'params file {path}: {problem}' if problem else None


def _rcl_error_line(error):
    """Return the first sentence of an RCLError text without rcl's source locations."""
    text = ' '.join(str(error).split())
    text = re.sub(r',? at /\S+:\d+', '', text)
    return text.replace('failed to initialize rcl: ', '').replace(
        'Failed to parse ROS arguments: ', '')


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


def _command_line_params(args, node_name):
    """
    Return [(name, text)] of the `-p name:=value` ROS arguments of args that reach node_name.

    Those without a node prefix (rcl gives them to every node) and those prefixed with
    node_name; args None: sys.argv.
    """
    argv = sys.argv[1:] if args is None else list(args)
    found = []
    in_ros = False
    for i, a in enumerate(argv):
        if a == '--ros-args':
            in_ros = True
        elif a == '--':
            in_ros = False
        elif in_ros and a in ('-p', '--param') and i + 1 < len(argv) and \
                ':=' in argv[i + 1]:
            lhs, text = argv[i + 1].split(':=', 1)
            prefix, _, name = lhs.rpartition(':')
            if prefix in ('', node_name):
                found.append((name, text))
    return found


def _rcl_value(text):
    """Return the value rcl makes of a `-p name:=text` (YAML; nan and inf are floats)."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(value, str):
        for kind in (int, float):
            try:
                return kind(value)
            except ValueError:
                pass
    return value


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        return isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and \
            len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def _setting_file(args, name):
    """Return the last --params-file of args that sets name in a section, or None."""
    last = None
    for path in _params_files(args):
        try:
            with open(path, encoding='utf-8') as f:
                data = yaml.safe_load(f)
        except (OSError, UnicodeError, yaml.YAMLError):
            continue
        for section in (data or {}).values() if isinstance(data, dict) else ():
            params = section.get('ros__parameters') if isinstance(section, dict) else None
            if isinstance(params, dict) and name in params:
                last = path
    return last


def _refusal(node, param):
    """Return why node would refuse setting param (descriptor, then its checks), or None."""
    params = node._call_pre_set_parameters_callback([param]) or [param]
    descriptors = {p.name: copy.deepcopy(node._descriptors[p.name]) for p in params
                   if p.name in node._descriptors}
    result = node._apply_descriptors(params, descriptors, False)
    for callback in node._on_set_parameters_callbacks if result.successful else ():
        result = callback(params)
        if not result.successful:
            break
    return None if result.successful else result.reason or 'refused'


def shadowed_parameters(node, args=None):
    """
    Check the command line's -p values that a params file shadows; return a refusal or None.

    ROS 2 gives a node's own section of a params file (`/**/gait_node:`) precedence over a
    -p without a node name, whatever the order: `--params-file config/snake.yaml -p
    rate_hz:=20.0` runs at the file's rate. Each such -p is logged as one warning naming
    the parameter and the value the node keeps; one that the node would refuse anyway (`-p
    omega:=nan`) is returned as one line (the node then exits 1, as for any bad -p).
    """
    given = getattr(node, '_parameter_overrides', {}) or {}
    for name, text in _command_line_params(args, node.get_name()):
        if name not in given or not node.has_parameter(name):
            continue
        value = _rcl_value(text)
        kept = given[name].value
        if _same(value, kept):
            continue
        try:
            reason = _refusal(node, Parameter(name, value=value))
        except (TypeError, ValueError, ParameterException) as e:
            reason = one_line(e)
        if reason:
            return f'-p {name}:={text} refused: {reason}'
        path = _setting_file(args, name) or 'a params file'
        node.get_logger().warning(
            f'-p {name}:={text} is shadowed by {path}: {node.get_name()} keeps {name} = '
            f'{kept!r} (a params file section for the node takes precedence over -p; set '
            f'it in a params file given after that one, or with ros2 param set)')
    return None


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
    in a params file or -p that the node does not declare is named in one warning, and so
    is a -p that a params file shadows (one the node would refuse is refused: exit 1).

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
            # Parsed first on their own: rcl_init would log "Failed to parse global
            # arguments" before the node could say what is wrong in its one line.
            rclpy.utilities.remove_ros_args(sys.argv if args is None else list(args))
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
            except (ValueError, ParameterException, NameValidationException, OSError,
                    UnicodeError, yaml.YAMLError) as e:
                rclpy.logging.get_logger(name).fatal(f'{failure}: {one_line(e)}')
                return 1
            refused = shadowed_parameters(node, args)
            if refused:
                rclpy.logging.get_logger(name).fatal(f'{failure}: {refused}')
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
