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
/diagnostics for every node, one way: one status per node and task, diagnostic_updater's shape.

The name is '<node name>: <task>', the device in hardware_id, the level one of 'ok', 'warn',
'error', the key/values as text. Imports the message types (not rclpy): nodes call it.
"""

import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

LEVELS = {'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
          'error': DiagnosticStatus.ERROR, 'stale': DiagnosticStatus.STALE}


def diagnostic_array(stamp: typing.Any, node_name: str, task: str, hardware_id: str,
                     level: str, message: str,
                     values: typing.Mapping[str, typing.Any] |
                     typing.Iterable[tuple[str, typing.Any]]) -> DiagnosticArray:
    """
    Return a DiagnosticArray with the one status of node_name's task, stamped stamp.

    level: 'ok', 'warn', 'error' or 'stale' (KeyError otherwise); values: a mapping or
    (key, value) pairs, in the order given, each value as str(value).
    """
    items = values.items() if isinstance(values, typing.Mapping) else values
    status = DiagnosticStatus(name=f'{node_name}: {task}', hardware_id=hardware_id,
                              level=LEVELS[level], message=message,
                              values=[KeyValue(key=k, value=str(v)) for k, v in items])
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [status]
    return msg
