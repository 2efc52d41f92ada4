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
A guard around node callbacks: an exception is logged and counted, never let out (no rclpy).

rclpy re-raises an exception from a subscription or timer callback out of spin(), which
ends the node. Inputs are validated at the root (snake_gait.commands); this guard is the
last line, so that a bug or an input nobody thought of costs one message or one tick, with
an error line naming the callback, instead of the robot's node.
"""

import functools


class CallbackGuard:
    """
    Wraps callbacks so that none lets an exception out; counts the ones it caught.

    logger: anything with error(text, throttle_duration_sec=...) (a node's logger).
    failures: {callback label: exceptions caught} (empty while none raised).
    """

    def __init__(self, logger, throttle_s=2.0):
        """Log through logger, at most once per throttle_s per call site."""
        self._logger = logger
        self._throttle_s = throttle_s
        self.failures = {}

    def wrap(self, callback, label):
        """Return callback wrapped: same arguments and result, None if it raised."""
        @functools.wraps(callback)
        def guarded(*args, **kwargs):
            try:
                return callback(*args, **kwargs)
            except Exception as e:  # noqa: B902 - the node must outlive any one callback
                self.failures[label] = self.failures.get(label, 0) + 1
                self._logger.error(
                    f'{label}: {type(e).__name__}: {e} (caught; the node keeps running, '
                    f'{self.failures[label]} so far)', throttle_duration_sec=self._throttle_s)
                return None
        return guarded
