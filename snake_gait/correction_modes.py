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
The head-correction modes by name: the feed-forward ones and the learned ones.

snake_gait.corrections holds the mode interface and the feed-forward modes (off, fixed,
kinematic); snake_gait.adaptive the learned ones (tuned, feedback). This module knows both,
so neither imports the other's registry. A new mode is one class registered here with
register_correction(name, factory).
"""

import typing

from snake_gait import registry
from snake_gait.adaptive import CorrectionTable, FeedbackCorrection, TunedCorrection
from snake_gait.corrections import Correction
from snake_gait.corrections import FixedCorrection, KinematicCorrection, OffCorrection

if typing.TYPE_CHECKING:
    from snake_gait.params import GaitParams

# factory(params) -> the mode's object
Factory = typing.Callable[['GaitParams'], Correction]
_MODES: dict[str, Factory] = {
    'off': OffCorrection,
    'fixed': FixedCorrection,
    'kinematic': KinematicCorrection,
    'tuned': TunedCorrection,
    'feedback': FeedbackCorrection,
}


def register_correction(name: str, factory: Factory) -> None:
    """Add a correction mode: factory(params) returns an object with gains() and trim()."""
    _MODES[name] = factory
    registry.add_correction(name)


def correction_modes() -> tuple[str, ...]:
    """Return the names of the correction modes available, in a stable order."""
    return registry.correction_modes()


def make_correction(params: 'GaitParams') -> Correction:
    """
    Return the correction object for params.head_correction.

    Raises ValueError, naming the mode, if it cannot be built (a missing or mismatched
    table): GaitParams only checks the name, the mode's own needs are checked here.
    """
    try:
        return _MODES[params.head_correction](params)
    except FileNotFoundError as e:
        raise ValueError(f'head_correction = {params.head_correction!r} cannot be used: '
                         f'{e}') from None


def check_correction(params: 'GaitParams') -> None:
    """Raise ValueError if the correction mode cannot be built (e.g. a missing table)."""
    make_correction(params)


def check_correction_table(params: 'GaitParams') -> None:
    """
    Raise ValueError, naming the file and the key, if params.correction_table is not a table.

    Read whatever the mode, so that a bad file is refused when it is set, not when a later
    switch to tuned or feedback first needs it. Then check_correction(params).
    """
    if params.correction_table:
        CorrectionTable.load(params.correction_table)
    check_correction(params)
