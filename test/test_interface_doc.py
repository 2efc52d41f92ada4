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

"""docs/interface.md, the nodes' contract, against the nodes: topics, frames, joint names."""

import pathlib
import re

from snake_common.joints import joint_names
from snake_sim import messages as bag

ROOT = pathlib.Path(__file__).resolve().parents[1]
NODES = ('snake_gait/gait_node.py', 'snake_gait/teleop_node.py', 'snake_sim/sim_node.py',
         'snake_driver/driver_node.py', 'snake_seek/target_node.py', 'snake_seek/seek_node.py')
# Topics the nodes do not create themselves but the contract names.
OTHERS = {'/tf_static'}


def _doc():
    return (ROOT / 'docs' / 'interface.md').read_text()


def _table_topics():
    text = _doc().split('## Topics', 1)[1].split('\n## ', 1)[0]
    out = set()
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if line.startswith('|') and len(cells) == 5 and cells[0] not in ('topic', '---'):
            out |= {t.strip() for t in cells[0].split(',')}
    return out


def _node_topics():
    out = set()
    for path in NODES:
        src = (ROOT / path).read_text()
        out |= set(re.findall(r"create_(?:publisher|subscription)\(\s*\w+,\s*'([^']+)'", src))
    return out


def test_every_topic_a_node_creates_is_in_the_contract_and_back():
    doc, code = _table_topics(), _node_topics()
    assert code - doc == set(), f'topics of the nodes missing from docs/interface.md: {code - doc}'
    assert doc - code - OTHERS == set(), f'topics no node creates: {doc - code - OTHERS}'


def test_the_frames_and_joint_names_are_the_code_s():
    doc = _doc()
    for frame in (bag.ODOM_FRAME, bag.BASE_FRAME, bag.IMU_FRAME, bag.CAMERA_FRAME,
                  'virtual_chassis', 'head_camera_link'):
        assert f'`{frame}`' in doc, frame
    names = joint_names(9)
    assert names[0] == 'joint_1_yaw' and names[8] == 'joint_1_pitch'
    assert '`joint_<k>_yaw` and `joint_<k>_pitch`, k = 1 .. n-1' in doc
    assert 'every yaw joint, then every pitch joint' in doc
