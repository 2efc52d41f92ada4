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
Joint names and ordering shared by every node (docs/interface.md, "Joint names").

Joint k (k = 1 .. n-1, head to tail) links segment k to segment k + 1; segment 1 is the
head. Each joint has a yaw and a pitch axis. A positive joint angle turns the part in front
of the joint (towards the head) relative to the part behind it in the positive REP-103
sense about that part's z axis (yaw: front turns left) or y axis (pitch: front tips down).
"""

DEFAULT_N_SEGMENTS = 9


def yaw_name(k: int) -> str:
    """Return the name of the yaw joint k (1-based, head to tail)."""
    return f'joint_{k}_yaw'


def pitch_name(k: int) -> str:
    """Return the name of the pitch joint k (1-based, head to tail)."""
    return f'joint_{k}_pitch'


def joint_names(n_segments: int = DEFAULT_N_SEGMENTS) -> list[str]:
    """
    Return all joint names in the canonical order: yaw 1..n-1, then pitch 1..n-1.

    Raises ValueError if n_segments is not an integer of at least 2.
    """
    n = check_n_segments(n_segments)
    return [yaw_name(k) for k in range(1, n)] + [pitch_name(k) for k in range(1, n)]


def check_n_segments(n_segments: object) -> int:
    """Return n_segments as an int, or raise ValueError naming the field and the range."""
    if isinstance(n_segments, bool) or not isinstance(n_segments, int) or not (
            2 <= n_segments <= 64):
        raise ValueError(f'n_segments = {n_segments!r} is not allowed: it must be an integer '
                         'in [2, 64]')
    return n_segments
