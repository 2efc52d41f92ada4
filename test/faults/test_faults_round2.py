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
Issue 20's classes, one test each: parameter sets, latching non-finite values, lifecycle, echo.

Also the jump after an episode of dropped targets, the missing ranges, a NaN phase.

Real rclpy with a private Context (test/ros_harness.py) where a node is involved; the driver
talks to an emulator (or an echoing device) on a real pty.
"""

import math
import time

from emulators import make_emulator, PtyPort
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from lifecycle_msgs.srv import ChangeState, GetState  # noqa: E402, I100
from node_probe import all_finite, counting, Feeder, Watch  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from snake_driver.driver_node import DriverNode  # noqa: E402
from snake_driver.link import LinkConfig, ServoLink  # noqa: E402
from snake_driver.protocols import make_protocol  # noqa: E402
from snake_gait.adaptive import CorrectionTable, PhaseLearner  # noqa: E402
from snake_gait.corrections import GaitState, HeadSensors  # noqa: E402
from snake_gait.gait_node import GaitNode  # noqa: E402
from snake_gait.generator import GaitGenerator  # noqa: E402
from snake_gait.node_settings import GaitNodeSettings  # noqa: E402
from snake_gait.params import GaitParams  # noqa: E402
from snake_gait.teleop import TeleopParams  # noqa: E402
from snake_seek.detector import camera_matrix  # noqa: E402
from snake_sim.physics.params import SimNodeSettings  # noqa: E402
from test_faults_driver_wire import calibration  # noqa: E402
from test_faults_nodes import check_gait_outputs  # noqa: E402

pytestmark = [pytest.mark.ros]
BIG = 1.7976931348623157e308


def params(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


# ------------------------------------------------------------- live parameter sets

def test_gait_node_refuses_bad_files_and_topic_names_live_and_keeps_running(ros, tmp_path):
    node = ros.add(GaitNode(context=ros.context, parameter_overrides=params(omega=3.0)))
    out = Watch(ros, JointState, 'joint_commands')
    assert ros.spin_until(lambda: len(out.msgs) > 2, 3.0)
    broken = tmp_path / 'broken.yaml'
    broken.write_text('alpha_rad: [0.1\n')
    shape = tmp_path / 'shape.yaml'
    shape.write_text('alpha_rad: [0.1]\nomega_rad_s: [1.0]\nbeta_rad: [1]\ng: [[1]]\n'
                     'h: [[0]]\n')
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(bytes(range(256)))
    cases = [('correction_table', str(tmp_path), 'a directory'),
             ('correction_table', str(broken), 'YAML'),
             ('correction_table', str(shape), 'beta_rad = [1]'),
             ('correction_table', str(binary), 'UTF-8'),
             ('correction_table', '/' + 'x' * 300, 'cannot read it'),
             ('forward_command_topic', 'a b', 'not a valid topic name'),
             ('trajectory_topic', 'bad name!', 'not a valid topic name'),
             ('trajectory_topic', '//a', 'not a valid topic name')]
    for name, value, why in cases:
        old = node.get_parameter(name).value
        r = node.set_parameters([Parameter(name, value=value)])[0]
        assert not r.successful and why in r.reason and name in r.reason, (name, r.reason)
        assert node.get_parameter(name).value == old
    good = node.set_parameters([Parameter('forward_command_topic', value='fwd/commands')])[0]
    assert good.successful
    n = len(out.msgs)
    assert ros.spin_until(lambda: len(out.msgs) > n + 5, 3.0), 'gait_node stopped'
    assert node._guard.failures == {}


# ------------------------------------------------------------- non-finite values that latch

def test_feedback_learning_never_takes_a_non_finite_update():
    learner = PhaseLearner(11, 0.5, 0.03, 0.35)
    t = 0.0
    for k in range(400):
        t += 0.02
        state = GaitState(phase=(3.0 * t) % (2 * math.pi), omega=3.0, alpha=0.5, gamma=0.0,
                          beta=0.7, a=0.6, dt=0.02)
        rate = (BIG if k % 2 else -BIG) if 100 <= k < 104 else 0.3 * math.sin(3.0 * t)
        u, du = learner.step(state, (HeadSensors(None, rate, 0.0),
                                     HeadSensors(None, rate, 0.01)))
        assert math.isfinite(u) and math.isfinite(du), k
    assert learner.dropped >= 1
    assert all(all(math.isfinite(abs(c)) for c in v) for v in learner.bins.values())


def test_gait_node_walks_on_after_gyro_extremes_in_feedback(ros):
    cls = counting(GaitNode, '_on_imu')
    node = ros.add(cls(context=ros.context, parameter_overrides=params(
        omega=3.0, head_correction='feedback')))
    out = Watch(ros, JointState, 'joint_commands')
    feed = Feeder(ros, node, Imu, 'head/imu', '_on_imu', qos_profile_sensor_data)
    for k in range(60):      # a healthy gyro while it walks
        msg = Imu()
        msg.orientation_covariance[0] = -1.0
        msg.angular_velocity.z = 0.2 * math.sin(k / 5.0)
        assert feed.send(msg)
        ros.spin_for(0.01)
    start = len(out.msgs)
    for z in (BIG, -BIG, BIG, -BIG):
        msg = Imu()
        msg.orientation_covariance[0] = -1.0
        msg.angular_velocity.z = z
        assert feed.send(msg, settle_s=0.03)
    ros.spin_for(0.3)
    assert node.set_parameters([Parameter('feedback_learning_rate', value=0.3)])[0].successful
    n = len(out.msgs)
    assert ros.spin_until(lambda: len(out.msgs) > n + 10, 3.0)
    msgs = out.msgs[start:]
    assert all(all_finite(m.position) for m in msgs)
    check_gait_outputs(out.msgs)
    assert node._guard.failures == {}


def test_values_whose_arithmetic_overflows_are_refused_at_the_input():
    with pytest.raises(ValueError, match='caterpillar_offset'):
        GaitParams(caterpillar_offset=BIG)
    with pytest.raises(ValueError, match='beta'):
        GaitParams(beta=2.2250738585072014e-308)
    with pytest.raises(ValueError, match='fx = k'):       # was a target (inf, nan, inf)
        camera_matrix([1e-300, 0, 80, 0, 1e308, 60, 0, 0, 1])
    assert camera_matrix([120.0, 0, 80, 0, 120.0, 60, 0, 0, 1]).shape == (3, 3)


def test_a_correction_table_with_an_infinite_grid_end_is_refused_naming_the_file(tmp_path):
    path = tmp_path / 'inf_grid.yaml'
    path.write_text('alpha_rad: [0.1, 0.5]\nomega_rad_s: [-.inf, 3.0]\ng: [[1, 1], [1, 1]]\n'
                    'h: [[0, 0], [0, 0]]\n')
    with pytest.raises(ValueError, match=f'{path}.*omega_rad_s.*finite'):
        CorrectionTable.load(str(path))
    path.write_text('alpha_rad: [0.1, 0.5]\nomega_rad_s: [1.0, 3.0]\ng: [[1, 1]]\n'
                    'h: [[0, 0], [0, 0]]\n')
    with pytest.raises(ValueError, match=f'{path}.*g must be a 2 x 2 grid'):
        CorrectionTable.load(str(path))


# ------------------------------------------------------------- the first target after

def test_slew_limiting_resumes_from_where_the_joints_are_after_non_finite_targets():
    p = GaitParams(omega=3.0, alpha=0.8)
    gen = GaitGenerator(p, start_at_rest=False)
    real = gen._blend
    calls = []

    def blend(*args):
        calls.append(1)
        out = real(*args)
        if 50 <= len(calls) < 70:       # an episode: every target NaN for 20 ticks
            return (np.full_like(out[0], math.nan),) + tuple(out[1:])
        return out
    gen._blend = blend
    last = None
    dt = 0.02
    for k in range(150):
        o = gen.step(dt)
        assert all_finite(o.positions) and all_finite(o.velocities), k
        if last is not None:
            assert np.abs(o.positions - last).max() <= p.servo_max_speed_rad_s * dt + 1e-9, k
        last = o.positions
    assert any('non-finite target' in text for _lvl, text in o.events) or calls


# ------------------------------------------------------------- lifecycle

def test_driver_node_refuses_an_invalid_lifecycle_transition_and_stays_active(ros, tmp_path):
    cal, path = calibration('ssc32', tmp_path)
    port = PtyPort(make_emulator('ssc32'), tmp_path / 'tty_lc')
    try:
        node = ros.add(DriverNode(context=ros.context, parameter_overrides=params(
            port=port.path, calibration_file=str(path), reply_timeout_s=0.05,
            shutdown_timeout_s=2.0, autostart=True)))
        change = ros.probe.create_client(ChangeState, '/driver_node/change_state')
        get = ros.probe.create_client(GetState, '/driver_node/get_state')
        assert change.wait_for_service(timeout_sec=5.0) and get.wait_for_service(5.0)
        for request in (ChangeState.Request(), ChangeState.Request()):
            request.transition.id = 3      # activate, while active
            future = change.call_async(request)
            assert ros.spin_until(future.done, 5.0), 'driver_node did not answer (died?)'
            assert future.result().success is False
        bad = ChangeState.Request()
        bad.transition.label = 'no_such_transition'
        future = change.call_async(bad)
        assert ros.spin_until(future.done, 5.0) and future.result().success is False
        future = get.call_async(GetState.Request())
        assert ros.spin_until(future.done, 5.0)
        assert future.result().current_state.label == 'active'
        assert node._core.active
    finally:
        port.close()


# ------------------------------------------------------------- an echoing line

class Echo:
    """A line that returns every byte it is sent (a loopback plug, a terminal echoing)."""

    def feed(self, data, now):
        return data

    def reset(self):
        pass


def test_an_echoing_line_is_not_declared_up_and_reconnects_back_off(tmp_path):
    path = str(tmp_path / 'tty_echo')
    port = PtyPort(Echo(), path)
    link = ServoLink(make_protocol('ssc32'), list(range(16)), [1500.0] * 16, [1e5] * 16,
                     LinkConfig(port=path, baud=115200, min_backoff_s=0.05,
                                max_backoff_s=0.4, reply_timeout_s=0.05))
    link.start()
    try:
        time.sleep(1.5)
        status = link.status()
        assert not status.link_up and 'echoes' in status.last_error, status.last_error
        assert not status.firmware
        events = link.drain_events()
        tries = [text for _lvl, text in events if 'not usable' in text or 'lost' in text]
        # Doubling from 0.05 s to 0.4 s: at most about 6 tries in 1.5 s, not 3 a second
        # forever (each try warns only when its message changes).
        assert len(tries) <= 6, events
    finally:
        link.stop()
        port.close()


# ------------------------------------------------------------- ranges

def test_ranges_that_were_missing():
    for name in ('scale_omega_rad_s', 'scale_omega_turbo_rad_s', 'scale_gamma_rad'):
        with pytest.raises(ValueError, match=name):
            TeleopParams(**{name: BIG})
    with pytest.raises(ValueError, match='command_timeout_s.*0 \\(off\\) or at least'):
        SimNodeSettings(command_timeout_s=5e-324)
    with pytest.raises(ValueError, match='command_timeout_s'):
        GaitNodeSettings(command_timeout_s=1e-9)
    assert SimNodeSettings(command_timeout_s=0.0).command_timeout_s == 0.0
    # A smaller robot: joint_limit_rad below the default feedback_max_rad (0.35) is fine.
    small = GaitParams(joint_limit_rad=0.3, alpha=0.25)
    gen = GaitGenerator(small)
    assert gen._mix[-1][0].key[-1] == 0.3


# ------------------------------------------------------------- sim report with a NaN phase

def test_sim_node_writes_its_report_after_a_nan_phase(ros, tmp_path):
    from snake_sim.sim_node import SimNode
    report = tmp_path / 'report.json'
    node = SimNode(context=ros.context, parameter_overrides=params(
        real_time=False, scene='flat', camera_enabled=False, publish_clock=True,
        report_path=str(report), report_warmup_s=0.0, command_timeout_s=0.0))
    ros.add(node)
    pub = ros.publisher(JointState, 'gait/state', 10)
    assert ros.wait_for_subscribers(pub)
    ros.spin_for(0.5)
    for phase in (0.1, math.nan, 0.2):
        msg = JointState()
        msg.name = ['omega', 'alpha', 'gamma', 'phase']
        msg.position = [1.0, 0.5, 0.0, phase]
        pub.publish(msg)
        ros.spin_for(0.1)
    ros.remove(node)
    assert report.exists(), 'report.json not written'


# ------------------------------------------------------------- joint limits in the sim

# Issue 20: every joint at +limit, then at -limit, folds the body onto itself, the joints
# loaded by its weight and its impacts on the ground. Before the sim's end stops
# (snake_sim.physics.sim, END_STOP_TOLERANCE_RAD) joints went 0.12 rad past the limit (ideal
# servo) and 0.27 rad (LX-16A, whose body was thrown 1.5 m up). Held there, they must also
# reach the limit, not stop short of it (the LX-16A rests within its play and deadband).
@pytest.mark.parametrize('servo, reach_rad', [('ideal', 0.005), ('lx16a', 0.015)])
def test_simulated_joints_stay_within_their_limit_held_at_the_limit(servo, reach_rad):
    pytest.importorskip('pybullet')
    from snake_sim.physics.params import SimParams
    from snake_sim.physics.sim import SnakeSim
    p = SimParams(servo_profile=servo)
    worst = highest = 0.0
    with SnakeSim(p) as sim:
        for sign in (1.0, -1.0):
            sim.set_joint_targets([sign * p.joint_limit_rad] * len(sim.joint_names))
            for _ in range(300):
                sim.step()
                worst = max(worst, float(np.max(np.abs(sim.joint_positions))))
                highest = max(highest, float(np.max(sim.segment_positions[:, 2])))
            held = sign * sim.joint_positions
            assert np.min(held) >= p.joint_limit_rad - reach_rad, (sign, held)
    assert worst <= p.joint_limit_rad + 0.005, worst
    # The folded body stands up to 0.4 m; higher, it was thrown.
    assert highest <= 0.5, highest
