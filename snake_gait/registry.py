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
The names of the gaits and of the head-correction modes, without their strategies.

params.py checks a gait and a mode against these lists without importing the strategies
(snake_gait.gaits, snake_gait.correction_modes), which import params for their types: the
lists are beneath both. The built-in names are listed here; register_gait and
register_correction add a new one here as well. Pure: it imports nothing of the project.
"""

import math

# The fastest wave a command may ask for (|omega|), rad/s: 3 cycles per second.
OMEGA_MAX_RAD_S = 6.0 * math.pi

_GAITS: list[str] = ['serpentine', 'caterpillar', 'sidewinding', 'rolling', 'turn_in_place']
_CORRECTIONS: list[str] = ['off', 'fixed', 'kinematic', 'tuned', 'feedback']


def gait_names() -> tuple[str, ...]:
    """Return the names of the gaits, in registration order."""
    return tuple(_GAITS)


def correction_modes() -> tuple[str, ...]:
    """Return the names of the head-correction modes, in a stable order."""
    return tuple(_CORRECTIONS)


def add_gait(name: str) -> None:
    """Add a gait's name (snake_gait.gaits.register_gait calls this)."""
    if name not in _GAITS:
        _GAITS.append(name)


def add_correction(name: str) -> None:
    """Add a correction mode's name (snake_gait.correction_modes.register_correction)."""
    if name not in _CORRECTIONS:
        _CORRECTIONS.append(name)
