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
Every parameter of every node, set live through its SetParameters service with hostile values.

The six nodes run in-process (real rclpy, a private Context); a probe node calls each one's
real `<node>/set_parameters` service, as `ros2 param set` does. First every parameter gets
every hostile value (a sweep: float extremes, subnormals, NaN, inf, huge and negative
integers, wrong types, empty, long and invalid names, a directory, a binary file, a UTF-16
file, a YAML error, a table of a wrong shape, lists of each), then hypothesis draws sets of one
to three parameters at once (a fixed seed: derandomize). For every set:

- the service answers (the node is alive: an exception in a parameter callback would end
  the spin, and the test with it);
- it is refused with a reason (and the parameter keeps its old value) or accepted; an
  accepted set is followed by outputs (the nodes that publish steadily), then undone;
- every output the node publishes over the run is finite; gait_node's joint targets stay
  within the joint limit and every step within the servo speed in force.

The figures (sets and output messages per node, refused, crashes, non-finite outputs,
longest output gap) are printed as FAULTS lines (`pytest -s`) and kept in SNAKE_FAULTS_REPORT.
"""

import math
import os
import time

from emulators import make_emulator, PtyPort
import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from geometry_msgs.msg import PointStamped  # noqa: E402, I100
from hypothesis import given, HealthCheck, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from node_probe import all_finite, record, Watch  # noqa: E402
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_driver.driver_node import DriverNode  # noqa: E402
from snake_gait.gait_node import GaitNode  # noqa: E402
from snake_gait.teleop_node import TeleopNode  # noqa: E402
from snake_seek.seek_node import SeekNode  # noqa: E402
from snake_seek.target_node import TargetNode  # noqa: E402
from snake_sim.sim_node import SimNode  # noqa: E402
from test_faults_driver_wire import calibration  # noqa: E402
from test_faults_nodes import stamp_dt_s  # noqa: E402

pytestmark = [pytest.mark.ros]
EXAMPLES = int(os.environ.get('SNAKE_FAULTS_PARAM_EXAMPLES', '40'))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                suppress_health_check=list(HealthCheck))
BIG = 1.7976931348623157e308
FLOAT_EXTREMES = [math.nan, math.inf, -math.inf, BIG, -BIG, 5e-324, -5e-324,
                  2.2250738585072014e-308, -0.0, 1e300]
INT_EXTREMES = [2 ** 63 - 1, -2 ** 63, -1, 0]
NAMES = ['', 'a b', 'bad name!', '/', '//a', '1abc', '~x', '{node}/x', 'x/', 'x' * 300,
         'é/ü']


def hostile_files(tmp_path):
    """Return paths of files and directories no parameter should take as its file."""
    d = tmp_path / 'hostile'
    d.mkdir()
    (d / 'binary.yaml').write_bytes(bytes(range(256)))
    (d / 'utf16.yaml').write_bytes('n_segments: 9\n'.encode('utf-16'))
    (d / 'broken.yaml').write_text('alpha_rad: [0.1\n')
    (d / 'shape.yaml').write_text('alpha_rad: [0.1, 0.2]\nomega_rad_s: [1.0]\nbeta_rad: [1]\n'
                                  'g: [[1.0]]\nh: [[0.0]]\n')
    (d / 'inf_grid.yaml').write_text('alpha_rad: [0.1, 0.5]\nomega_rad_s: [-.inf, 3.0]\n'
                                     'g: [[1, 1], [1, 1]]\nh: [[0, 0], [0, 0]]\n')
    return [str(d), str(d / 'binary.yaml'), str(d / 'utf16.yaml'), str(d / 'broken.yaml'),
            str(d / 'shape.yaml'), str(d / 'inf_grid.yaml'), str(d / 'missing.yaml'),
            '/' + 'p' * 300 + '.yaml']


def hostile_values(files):
    """Every hostile value, of every type a parameter can have."""
    return (FLOAT_EXTREMES + INT_EXTREMES + [True, False] + NAMES + files +
            [[], [math.nan, 1.0], [BIG, -BIG], ['a b', ''], ['joint_1_yaw'] * 3, [1, 2],
             [True, False], [b'\x00', b'\xff']])


def value_strategy(files):
    """Draw a hostile value: any float, any int, text, a file, a list of them."""
    scalars = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
        st.sampled_from(FLOAT_EXTREMES), st.integers(-2 ** 63, 2 ** 63 - 1),
        st.booleans(), st.sampled_from(NAMES + files),
        st.text(st.characters(min_codepoint=32, max_codepoint=0x2FFF,
                              blacklist_categories=('Cs',)), max_size=20))
    return st.one_of(scalars, st.lists(st.floats(allow_nan=True), max_size=4),
                     st.lists(st.sampled_from(NAMES), max_size=3),
                     st.lists(st.integers(-2 ** 63, 2 ** 63 - 1), max_size=3))


def parameter(name, value):
    """Return an rclpy Parameter of value (bytes lists as a byte array)."""
    if isinstance(value, list) and value and isinstance(value[0], bytes):
        return Parameter(name, Parameter.Type.BYTE_ARRAY, value)
    return Parameter(name, value=value)


class ParamProbe:
    """Sets a node's parameters through its SetParameters service; keeps the figures."""

    def __init__(self, ros, node, out, check_out, steady):
        """out: a Watch of the node's main output; check_out(msgs) asserts on new ones."""
        self.ros, self.node, self.out = ros, node, out
        self.check_out, self.steady = check_out, steady
        self.client = ros.probe.create_client(
            SetParameters, f'{node.get_fully_qualified_name()}/set_parameters')
        assert self.client.wait_for_service(timeout_sec=5.0), 'no set_parameters service'
        self.names = sorted(n for n in node._parameters
                            if n not in ('use_sim_time', 'start_type_description_service'))
        self.initial = {n: node.get_parameter(n).value for n in node._parameters}
        self.sets = self.refused = self.accepted = 0
        self.checked = 0
        self.nonfinite = 0      # output messages with a value that is not finite

    def call(self, params):
        request = SetParameters.Request()
        request.parameters = [p.to_parameter_msg() for p in params]
        future = self.client.call_async(request)
        assert self.ros.spin_until(future.done, 10.0), \
            f'{self.node.get_name()} did not answer set_parameters {_text(params)}'
        return future.result().results

    def apply(self, params):
        """
        Set params in one request; assert each is refused with a reason or accepted.

        The service sets each parameter on its own (set_parameters, not atomically): a
        refused one keeps its old value; the accepted ones are followed by outputs, then
        undone.
        """
        before = {p.name: self.node.get_parameter(p.name).value for p in params}
        results = self.call(params)
        self.sets += len(params)
        assert len(results) == len(params)
        accepted = []
        for p, r in zip(params, results):
            if r.successful:
                accepted.append(p)
                continue
            self.refused += 1
            assert r.reason, (p.name, p.value)
            assert _same(self.node.get_parameter(p.name).value, before[p.name]), p.name
        if not accepted:
            return False
        self.accepted += len(accepted)
        if self.steady:
            seen = len(self.out.msgs)
            assert self.ros.spin_until(lambda: len(self.out.msgs) >= seen + 2, 5.0), \
                f'{self.node.get_name()} stopped publishing after {_text(accepted)}'
        self.check()
        undo = [Parameter(p.name, value=self.initial[p.name]) for p in accepted]
        assert all(r.successful for r in self.call(undo)), f'cannot undo {_text(accepted)}'
        return True

    def check(self):
        new = self.out.msgs[self.checked:]
        self.nonfinite += sum(not _finite_msg(m) for m in new)
        if new:
            self.check_out(self.out.msgs[max(0, self.checked - 1):])
            self.checked = len(self.out.msgs)

    def sweep(self, values):
        """Set every parameter to every value, one at a time."""
        for name in self.names:
            for v in values:
                if self.node.describe_parameter(name).read_only and not isinstance(v, float):
                    continue     # read-only: refused by rclpy whatever the value; a few do
                try:
                    p = parameter(name, v)
                except (TypeError, ValueError):
                    continue
                if p.type_ == ParameterType.PARAMETER_NOT_SET:
                    continue
                self.apply([p])

    def report(self, label, start_s):
        self.ros.spin_for(0.2)
        self.check()
        gap = self.out.longest_gap_s() if self.steady else float('nan')
        guard = getattr(self.node, '_guard', None)
        caught = sum(guard.failures.values()) if guard is not None else 0
        # Still answering at the end (call() fails the test if it does not): no crash.
        alive = self.call([Parameter(self.names[0], value=self.initial[self.names[0]])])
        record(label, 'set_parameters', self.sets, gap, 0.0, refused=self.refused,
               accepted=self.accepted, outputs=len(self.out.msgs),
               crashes=0 if len(alive) == 1 else 1,
               nonfinite_outputs=self.nonfinite, tracebacks=caught,
               run_s=round(time.monotonic() - start_s, 2))
        assert self.sets >= len(self.names) and self.nonfinite == 0 and caught == 0, \
            (self.nonfinite, guard.failures if guard is not None else None)


def _finite_msg(m):
    if hasattr(m, 'point'):
        return all_finite((m.point.x, m.point.y, m.point.z))
    return all_finite(m.position) and all_finite(m.velocity)


def _text(params):
    return ', '.join(f'{p.name} = {p.value!r}'[:120] for p in params)


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        return list(a) == list(b) or (len(a) == len(b) and all(_same(x, y)
                                                               for x, y in zip(a, b)))
    return a == b


def run(ros, tmp_path, node, out, check_out, steady, label):
    start = time.monotonic()
    if steady:
        assert ros.spin_until(lambda: len(out.msgs) > 2, 5.0), f'{label} publishes nothing'
    probe = ParamProbe(ros, node, out, check_out, steady)
    files = hostile_files(tmp_path)
    probe.sweep(hostile_values(files))
    names = probe.names

    @FUZZ
    @given(st.lists(st.tuples(st.sampled_from(names), value_strategy(files)), min_size=1,
                    max_size=3, unique_by=lambda t: t[0]))
    def one(pairs):
        params = []
        for name, value in pairs:
            try:
                params.append(parameter(name, value))
            except (TypeError, ValueError):
                return
        probe.apply(params)
    one()
    probe.report(label, start)
    return probe


def finite_states(msgs):
    for m in msgs:
        assert all_finite(m.position) and all_finite(m.velocity), m


# ------------------------------------------------------------------------- the nodes

def test_every_gait_node_parameter_through_set_parameters(ros, tmp_path):
    node = ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('omega', value=3.0), Parameter('head_correction', value='feedback')]))
    speeds = {}

    class Out(Watch):
        def _got(self, msg):
            super()._got(msg)
            speeds[len(self.msgs) - 1] = node._params.servo_max_speed_rad_s
    out = Out(ros, JointState, 'joint_commands')

    def check(msgs):
        base = len(out.msgs) - len(msgs)
        for k, (prev, msg) in enumerate(zip(msgs, msgs[1:])):
            assert all_finite(msg.position) and all_finite(msg.velocity)
            assert max(abs(x) for x in msg.position) <= math.pi + 1e-9
            speed = max(speeds.get(base + k, 0.0), speeds.get(base + k + 1, 0.0))
            dt = stamp_dt_s(prev, msg)
            step = max(abs(a - b) for a, b in zip(msg.position, prev.position))
            assert step <= speed * dt + 1e-9, (step, speed, dt)
    run(ros, tmp_path, node, out, check, True, 'gait_node')


def test_every_sim_node_parameter_through_set_parameters(ros, tmp_path):
    node = ros.add(SimNode(context=ros.context, parameter_overrides=[
        Parameter('real_time', value=False), Parameter('scene', value='flat'),
        Parameter('camera_enabled', value=False), Parameter('publish_clock', value=True)]))
    out = Watch(ros, JointState, 'joint_states')
    run(ros, tmp_path, node, out, finite_states, True, 'sim_node')


def test_every_driver_node_parameter_through_set_parameters(ros, tmp_path):
    cal, path = calibration('ssc32', tmp_path)
    port = PtyPort(make_emulator('ssc32'), tmp_path / 'tty_params')
    try:
        node = ros.add(DriverNode(context=ros.context, parameter_overrides=[
            Parameter('port', value=port.path), Parameter('calibration_file', value=str(path)),
            Parameter('reply_timeout_s', value=0.05), Parameter('query_rate_hz', value=20.0),
            Parameter('shutdown_timeout_s', value=2.0), Parameter('autostart', value=True)]))
        out = Watch(ros, JointState, 'joint_states')
        run(ros, tmp_path, node, out, finite_states, True, 'driver_node')
    finally:
        port.close()


def test_every_teleop_node_parameter_through_set_parameters(ros, tmp_path):
    node = ros.add(TeleopNode(context=ros.context))
    out = Watch(ros, JointState, 'gait/command')
    run(ros, tmp_path, node, out, finite_states, False, 'teleop_node')


def test_every_seek_node_parameter_through_set_parameters(ros, tmp_path):
    node = ros.add(SeekNode(context=ros.context, parameter_overrides=[
        Parameter('enabled', value=True)]))
    out = Watch(ros, JointState, 'gait/command')
    run(ros, tmp_path, node, out, finite_states, False, 'seek_node')


def test_every_target_node_parameter_through_set_parameters(ros, tmp_path):
    node = ros.add(TargetNode(context=ros.context))
    out = Watch(ros, PointStamped, 'target')

    def check(msgs):
        for m in msgs:
            assert all_finite((m.point.x, m.point.y, m.point.z))
    run(ros, tmp_path, node, out, check, False, 'target_node')
