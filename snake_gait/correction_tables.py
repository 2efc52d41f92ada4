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
Which packaged tuned-correction table fits a robot.

A table is tuned for one robot: its n_segments and beta (from kn) are in the table's
metadata, and so is the simulated robot it was tuned on (sim_params: spacing, masses, ...).
The packaged tables are config/head_correction_table.yaml (the 9-segment thesis robot, the
default) and every config/head_correction_tables/*.yaml, from the installed share directory
first, then the source tree. find_table picks the first whose n_segments and beta match.
"""

import copy
import math
import os
import typing
import warnings

from snake_common.resources import config_dirs
import yaml

if typing.TYPE_CHECKING:
    from snake_gait.params import GaitParams

DEFAULT_TABLE = 'head_correction_table.yaml'
TABLE_DIR = 'head_correction_tables'
BETA_TOLERANCE_RAD = 1e-6
# Relative difference of a geometry field beyond which a table is called a mismatch.
GEOMETRY_TOLERANCE = 1e-3
_READ: dict[str, tuple[int, dict[str, typing.Any]]] = {}


def packaged_tables() -> list[str]:
    """Return the paths of every packaged table, the default first, without duplicates."""
    out, names = [], set()
    for d in config_dirs():
        found = [d / DEFAULT_TABLE] + sorted((d / TABLE_DIR).glob('*.yaml'))
        for path in found:
            key = path.relative_to(d).as_posix()
            if path.is_file() and key not in names:
                names.add(key)
                out.append(str(path))
    return out


def read_table(path: str) -> dict[str, typing.Any]:
    """
    Return the contents of the correction-table file at path (a mapping of its own).

    The one reader of the table YAML (the tuned mode's CorrectionTable.load, table_meta and
    snake-tune use it), cached by path and modification time; each caller gets a copy.
    Raises ValueError naming the file for one that cannot be read (a directory, not there),
    is not UTF-8 text, is not YAML (with the line) or is not a mapping.
    """
    try:
        stamp = os.stat(path).st_mtime_ns
        hit = _READ.get(path)
        if hit is None or hit[0] != stamp:
            with open(path, encoding='utf-8') as f:
                data = yaml.safe_load(f)
        else:
            data = hit[1]
    except OSError as e:
        raise ValueError(f'{path}: cannot read the correction table ({e.strerror or e})'
                         ) from None
    except UnicodeDecodeError:
        raise ValueError(f'{path}: not a correction table (not a UTF-8 text file)') from None
    except yaml.YAMLError as e:
        mark = getattr(e, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        raise ValueError(f'{path}: correction table YAML error{where}: '
                         f'{getattr(e, "problem", None) or e}') from None
    if hit is None or hit[0] != stamp:
        if not isinstance(data, dict):
            raise ValueError(f'{path}: not a correction table (expected a mapping)')
        hit = _READ[path] = (stamp, data)
    return copy.deepcopy(hit[1])


def table_meta(path: str) -> dict[str, typing.Any]:
    """
    Return the metadata of the table at path: n_segments, beta_rad, kn, sim_params.

    Raises OSError, yaml.YAMLError or ValueError for an unreadable file (read_table).
    """
    data = read_table(path)
    return {'n_segments': data.get('n_segments'), 'beta_rad': data.get('beta_rad'),
            'kn': data.get('kn'), 'sim_params': dict(data.get('sim_params') or {})}


def matches(meta: dict[str, typing.Any], n_segments: int, beta_rad: float) -> bool:
    """Return whether a table's metadata is for n_segments and beta_rad."""
    try:
        return (int(meta['n_segments']) == int(n_segments)
                and abs(float(meta['beta_rad']) - float(beta_rad)) <= BETA_TOLERANCE_RAD)
    except (KeyError, TypeError, ValueError):
        return False


def geometry_mismatch(meta: dict[str, typing.Any],
                      geometry: dict[str, typing.Any] | None) -> str:
    """
    Return 'name: table x, robot y' for each geometry field that differs ('' if none).

    geometry: SimParams fields of the robot (for example {'spacing_m': 0.12}); fields the
    table does not record are not compared.
    """
    recorded = meta.get('sim_params') or {}
    diffs = []
    for name, value in sorted((geometry or {}).items()):
        if name not in recorded:
            continue
        ref = recorded[name]
        if isinstance(value, (int, float)) and isinstance(ref, (int, float)):
            same = math.isclose(float(value), float(ref), rel_tol=GEOMETRY_TOLERANCE)
        else:
            same = value == ref
        if not same:
            diffs.append(f'{name}: table {ref}, robot {value}')
    return '; '.join(diffs)


def find_table(n_segments: int, beta_rad: float, explicit_path: str = '',
               geometry: dict[str, typing.Any] | None = None,
               warn: typing.Callable[[str], object] | None = None) -> str | None:
    """
    Return the path of the table for this robot, or None when no packaged table fits.

    explicit_path (the correction_table parameter) wins whenever it is given, matching or
    not (the caller checks it). Otherwise the packaged tables are searched for n_segments and
    beta_rad (rad). geometry: optional SimParams fields of the robot; a matching table tuned
    on another geometry is still returned, with a warning through warn(text) (default
    warnings.warn), since a table for the right wave on a slightly different body is better
    than none.
    """
    if explicit_path:
        return os.path.expanduser(explicit_path)
    for path in packaged_tables():
        try:
            meta = table_meta(path)
        except (OSError, ValueError, yaml.YAMLError):
            continue
        if matches(meta, n_segments, beta_rad):
            diff = geometry_mismatch(meta, geometry)
            if diff:
                text = (f'correction table {path} was tuned on another geometry ({diff}): '
                        'run snake-tune --table for this robot')
                (warn or warnings.warn)(text)
            return path
    return None


def table_for(params: 'GaitParams') -> str | None:
    """Return find_table for GaitParams params (their correction_table as the override)."""
    return find_table(params.n_segments, params.beta_rad, params.correction_table)
