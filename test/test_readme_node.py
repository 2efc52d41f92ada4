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

"""The README's gait_node parameter table and topic table match the code."""

import pathlib
import re

import pytest
from rclpy.parameter import Parameter

from snake_gait.gait_node import GaitNode

README = pathlib.Path(__file__).resolve().parents[1] / 'README.md'


def table_after(heading):
    text = README.read_text()
    start = text.index(heading)
    rows = []
    for line in text[start:].splitlines()[1:]:
        if line.startswith('|'):
            rows.append([c.strip() for c in line.strip('|').split('|')])
        elif rows:
            break
    return rows[2:]     # skip the header and the rule


def test_gait_node_parameter_table_matches_the_node(ros):
    node = ros.add(GaitNode(context=ros.context))
    declared = {n for n in node._parameters if n not in ('use_sim_time',
                                                         'start_type_description_service')}
    rows = table_after('### gait_node parameters')
    documented = {r[0].strip('`') for r in rows}
    assert documented == declared
    for name, _type, default, *_ in rows:
        default = default.strip('`')
        value = node.get_parameter(name.strip('`')).value
        if name == '`controller_joints`':    # derived from n_segments: every joint
            assert value == [f'joint_{k}_{axis}' for axis in ('yaw', 'pitch')
                             for k in range(1, 9)]
        elif isinstance(value, bool):
            assert default == str(value).lower()
        elif isinstance(value, float):
            assert float(default) == pytest.approx(value, rel=1e-3, abs=1e-9)
        elif isinstance(value, str):
            assert default == (value or "''")
        else:
            assert default == str(value)


def test_topic_table_names_every_topic_of_the_gait_node(ros):
    node = ros.add(GaitNode(context=ros.context,
                            parameter_overrides=[Parameter('rate_hz', value=50.0)]))
    rows = table_after('### Topics')
    documented = set()
    for r in rows:
        documented |= {t.strip() for t in re.split(r',', r[0])}
    # The node runs in the root namespace, so its relative topics come back as /<name>.
    topics = {name.lstrip('/') for name, _ in node.get_topic_names_and_types()}
    ours = {t for t in topics if t in ('joint_commands', 'gait/state', 'gait/command',
                                       'cmd_vel', 'head/imu')}
    assert len(ours) == 5
    assert ours <= documented
    # And the interface spec's topics are all there.
    for t in ('joy', 'joint_states', 'odom', 'head_camera/image_raw',
              'head_camera/camera_info', '/clock', '/diagnostics'):
        assert t in documented
