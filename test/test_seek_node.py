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
seek_node in-process with real rclpy: PointStamped targets in, gait/command out.

It must not drive until enabled (the SetBool service or the parameter), turn toward a
target on its left with gamma > 0, stop at the stop distance, stop when the target is lost
and then search, and fall silent after one stop when disabled again.
"""

import math
import pathlib

from geometry_msgs.msg import PointStamped
import pytest
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from snake_seek.behaviour import SeekParams
from snake_seek.detector import angles_to_ray
from snake_seek.seek_node import SeekNode
from snake_seek.target_node import TargetNode
from snake_sim.physics.params import SimParams
from std_msgs.msg import String
from std_srvs.srv import SetBool
import yaml

pytestmark = pytest.mark.ros

NS = 'snake'
FAST = {'hold_s': 0.2, 'lost_timeout_s': 0.4, 'bearing_window_s': 0.3, 'rate_hz': 50.0}


class Rig:
    """A seek_node under /snake with a target publisher and gait/command, state listeners."""

    def __init__(self, ros, **params):
        self.ros = ros
        self.logs = ros.listen(Log, '/rosout', QoSProfile(
            depth=200, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        values = dict(FAST)
        values.update(params)
        self.node = ros.add(SeekNode(context=ros.context, namespace=NS, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()]))
        self.target = ros.publisher(PointStamped, f'/{NS}/target')
        self.cmds = ros.listen(JointState, f'/{NS}/gait/command', QoSProfile(
            depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.states = ros.listen(String, f'/{NS}/seek/state', QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.client = ros.probe.create_client(SetBool, f'/{NS}/seek/enable')
        assert ros.wait_for_subscribers(self.target)
        assert ros.spin_until(lambda: self.node._pub_cmd.get_subscription_count() >= 1)
        assert ros.spin_until(self.client.service_is_ready, 5.0)

    def enable(self, on=True):
        future = self.client.call_async(SetBool.Request(data=on))
        assert self.ros.spin_until(future.done, 5.0)
        return future.result()

    def point(self, bearing_deg, distance_m, age_s=0.0, xyz=None):
        msg = PointStamped()
        now = self.ros.probe.get_clock().now().nanoseconds * 1e-9 - age_s
        msg.header.stamp.sec = int(now)
        msg.header.stamp.nanosec = int((now % 1.0) * 1e9)
        msg.header.frame_id = 'head_camera_optical_frame'
        ray = angles_to_ray(math.radians(bearing_deg), 0.0) * distance_m
        msg.point.x, msg.point.y, msg.point.z = (float(v) for v in (xyz or ray))
        return msg

    def feed(self, duration_s, *args, **kwargs):
        """Publish a target point every 50 ms (20 Hz, a camera's rate) for duration_s."""
        end = self.ros.probe.get_clock().now().nanoseconds * 1e-9 + duration_s
        while self.ros.probe.get_clock().now().nanoseconds * 1e-9 < end:
            self.target.publish(self.point(*args, **kwargs))
            self.ros.spin_for(0.05)

    def last(self):
        assert self.cmds, 'no gait/command'
        msg = self.cmds[-1]
        assert list(msg.name) == ['omega', 'alpha', 'gamma']
        return dict(zip(msg.name, msg.position))

    def state(self):
        return self.states[-1].data if self.states else None

    def warnings(self, text):
        return [m.msg for m in self.logs if m.name.endswith('seek_node') and
                m.level >= Log.WARN and text in m.msg]


def test_disabled_at_start_it_sends_nothing(ros):
    rig = Rig(ros)
    rig.feed(1.0, 20.0, 2.0)
    assert not rig.cmds, 'seek_node drove before it was enabled'
    assert rig.state() == 'idle'
    assert rig.node.get_parameter('enabled').value is False


def test_enabled_it_turns_toward_a_target_on_the_left_and_stops_at_the_distance(ros):
    rig = Rig(ros)
    reply = rig.enable()
    assert reply.success and reply.message == 'seek enabled'
    assert rig.node.get_parameter('enabled').value is True
    rig.feed(0.8, 25.0, 2.5)
    cmd = rig.last()
    assert rig.state() == 'approach'
    assert cmd['gamma'] > 0.05, cmd          # left: positive gamma
    assert cmd['omega'] == pytest.approx(SeekParams().approach_omega_rad_s)
    rig.feed(0.8, -25.0, 2.5)
    assert rig.last()['gamma'] < -0.05       # and to the right, negative
    # Closer than stop_distance_m (0.30 m): stopped.
    rig.feed(0.6, 0.0, 0.25)
    assert rig.state() == 'arrived'
    assert rig.last()['omega'] == 0.0


def test_a_lost_target_stops_then_searches_toward_where_it_was(ros):
    rig = Rig(ros)
    rig.enable()
    rig.feed(0.5, -20.0, 2.0)                # last seen on the right
    assert rig.last()['omega'] > 0.0
    assert ros.spin_until(lambda: rig.state() == 'lost', 1.0)
    assert rig.last()['omega'] == 0.0
    assert ros.spin_until(lambda: rig.state() == 'search', 2.0)
    ros.spin_for(0.1)
    cmd = rig.last()
    p = SeekParams()
    assert cmd['omega'] == pytest.approx(p.search_omega_rad_s)
    assert cmd['gamma'] == pytest.approx(-p.search_gamma_rad)      # toward the right


def test_disabling_sends_one_stop_then_nothing(ros):
    rig = Rig(ros)
    rig.enable()
    rig.feed(0.5, 10.0, 2.0)
    assert rig.last()['omega'] > 0.0
    reply = rig.enable(False)
    assert reply.success and reply.message == 'seek disabled'
    ros.spin_for(0.2)
    n = len(rig.cmds)
    assert rig.last()['omega'] == 0.0 and rig.last()['gamma'] == 0.0
    rig.feed(0.6, 10.0, 2.0)
    assert len(rig.cmds) == n, 'seek_node kept publishing while disabled'
    assert rig.state() == 'idle'
    assert rig.enable(False).message == 'seek disabled (it already was)'


def test_a_command_from_another_node_takes_over(ros):
    # teleop_node with its deadman held: the pad wins, the seek steps aside without a stop.
    # What seek_node itself sends is recorded at its source: on the gait/command topic its
    # commands and the pad's come from two writers, and DDS does not order them between
    # writers (one it published just before the takeover can arrive after the pad's).
    rig = Rig(ros)
    sent = []
    publish = rig.node._publish_command

    def record(omega, alpha, gamma):
        # While enabled it drives; a command sent while disabled is the stop of disabling.
        sent.append(rig.node._core.enabled)
        publish(omega, alpha, gamma)

    rig.node._publish_command = record
    rig.enable()
    rig.feed(0.4, 10.0, 2.0)
    assert ros.spin_until(lambda: rig.cmds, 10.0), 'seek_node sent no gait/command'
    pad = ros.publisher(JointState, f'/{NS}/gait/command')
    # Matched by seek_node's subscription and the rig's listener (the data path, not only
    # the graph: a message published before the match is lost).
    assert ros.wait_for_subscribers(pad, count=2, timeout_s=10.0)
    msg = JointState(name=['omega', 'alpha', 'gamma'], position=[1.0, 0.5, -0.2])
    # The stamp of seek_node's own last command (as on a coarse /clock): still the pad's.
    msg.header.stamp = rig.cmds[-1].header.stamp
    pad.publish(msg)
    assert ros.spin_until(lambda: not rig.node._core.enabled, 10.0)
    assert ros.spin_until(lambda: rig.warnings('seek disabled, the other node drives'), 10.0)
    assert ros.spin_until(lambda: any(list(m.position) == [1.0, 0.5, -0.2] for m in rig.cmds),
                          10.0), 'the pad command did not arrive'
    ros.spin_for(0.3)
    assert sent and all(sent), 'seek sent a stop (or anything) once the other node drove'
    assert rig.node.get_parameter('enabled').value is False


def test_parameter_ranges_are_the_ones_seekparams_enforces(ros):
    # The descriptors' ranges (what `ros2 param describe` shows) come from SeekParams' field
    # metadata; past the top SeekParams refuses, and every default lies within its range.
    from snake_common.fields import specs
    node = ros.add(SeekNode(context=ros.context))
    for f, s in specs(SeekParams):
        low, high = s.low_value, s.high_value
        default = getattr(SeekParams(), f.name)
        assert low <= default <= high, f.name
        d = node.describe_parameters([f.name])[0]
        ranges = d.integer_range or d.floating_point_range
        assert (ranges[0].from_value, ranges[0].to_value) == pytest.approx((low, high)), f.name
        if isinstance(default, float):
            with pytest.raises(ValueError, match=f.name):
                SeekParams(**{f.name: high * 1.01 + 0.01})


def test_the_enabled_parameter_starts_it_searching(ros):
    rig = Rig(ros, enabled=True)
    assert ros.spin_until(lambda: rig.cmds and rig.state() == 'search', 2.0)
    assert rig.last()['gamma'] == pytest.approx(SeekParams().search_gamma_rad)   # left first
    rig.node.set_parameters([Parameter('enabled', value=False)])
    ros.spin_for(0.2)
    assert rig.last()['omega'] == 0.0


def test_nan_and_stale_points_count_as_lost(ros):
    rig = Rig(ros)
    rig.enable()
    rig.feed(0.6, 0.0, 2.0, xyz=(math.nan, 0.0, 2.0))
    assert ros.spin_until(lambda: rig.warnings('not finite'), 2.0)
    assert len(rig.warnings('not finite')) == 1            # throttled
    assert rig.state() == 'search'                          # never seen
    rig.feed(0.6, 15.0, 2.0, age_s=3.0)
    assert ros.spin_until(lambda: rig.warnings('3.0'), 2.0)
    assert rig.state() == 'search'
    rig.feed(0.4, 15.0, 2.0)
    assert rig.state() == 'approach'


def test_bad_parameters_are_refused_by_name(ros):
    with pytest.raises(ValueError, match='resume_distance_m'):
        SeekNode(context=ros.context, parameter_overrides=[
            Parameter('stop_distance_m', value=0.5), Parameter('resume_distance_m', value=0.4)])
    rig = Rig(ros)
    result = rig.node.set_parameters([Parameter('slow_omega_rad_s', value=5.0)])[0]
    assert not result.successful and 'slow_omega_rad_s' in result.reason
    assert rig.node.set_parameters([Parameter('stop_distance_m', value=0.5)])[0].successful
    assert rig.node._core.params.stop_distance_m == 0.5


def test_config_seek_yaml_loads_into_both_nodes_and_sets_the_seek_scene(ros):
    # What differs from the defaults, only (test_config_files): both nodes take the file.
    data = yaml.safe_load((pathlib.Path(__file__).resolve().parents[1] / 'config' /
                           'seek.yaml').read_text())
    assert set(data) == {'/**/target_node', '/**/seek_node', '/**/sim_node'}
    for key, cls in (('/**/target_node', TargetNode), ('/**/seek_node', SeekNode)):
        values = data[key]['ros__parameters']
        node = cls(context=ros.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        for name, value in values.items():
            assert node.get_parameter(name).value == value, name
        node.destroy_node()
    assert SimParams(objects=data['/**/sim_node']['ros__parameters']['scene']).objects == (
        'seek',)
