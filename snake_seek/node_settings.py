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
target_node's and seek_node's own settings, declared once (snake_common.fields).

The seek behaviour's parameters are SeekParams (snake_seek.behaviour); these are the
nodes' other settings. Pure dataclasses: the nodes declare their parameters from them and
tools/param_tables.py writes the docs tables from them.
"""

import dataclasses

from snake_common.fields import field, validate
from snake_seek.detector import KINDS


@dataclasses.dataclass(frozen=True)
class TargetNodeSettings:
    """target_node's settings: the detector and its outputs."""

    kind: str = field('color', 'target kind (aruco needs cv2.aruco: OpenCV >= 4.7, or 4.6 '
                      'with contrib)', choices=KINDS, read_only=True)
    detector_config: str = field(
        '', 'detector YAML (snake_seek.detector fields plus kind)', read_only=True,
        note="'' = the packaged config/seek/red_can.yaml for color, the ArucoParams defaults "
        '(DICT_4X4_50, any id, 0.10 m) for aruco')
    publish_debug_image: bool = field(True, 'publish the annotated image on '
                                      'head_camera/target_image (drawn only while someone '
                                      'subscribes)')
    diagnostics_rate_hz: float = field(1.0, 'diagnostics rate (wall time)', 'Hz', 0.01, 100.0,
                                       read_only=True)

    def __post_init__(self) -> None:
        validate(self)


@dataclasses.dataclass(frozen=True)
class SeekNodeSettings:
    """seek_node's settings beside SeekParams: enabling, rate, yielding, staleness."""

    enabled: bool = field(False, 'true: seek (drive gait/command); false: one stop, then '
                          'silent. Also set by the seek/enable service')
    rate_hz: float = field(20.0, 'gait/command rate while enabled (gait_node stops after its '
                           'command_timeout_s without one)', 'Hz', 1.0, 200.0, read_only=True)
    yield_to_others: bool = field(True, 'true: a gait/command from another node (teleop_node '
                                  'while its deadman is held) disables the seek, so the pad '
                                  'always wins')
    target_timeout_s: float = field(0.5, 'a target point whose stamp is older than this (node '
                                    'clock) counts as not seen', 's', 0.01, 60.0)
    diagnostics_rate_hz: float = field(1.0, 'diagnostics rate (wall time)', 'Hz', 0.01, 100.0,
                                       read_only=True)

    def __post_init__(self) -> None:
        validate(self)
