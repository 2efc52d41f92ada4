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

"""Finding the package's data files, installed (share/snake_robot) or in a source tree."""

import os
import pathlib

PACKAGE = 'snake_robot'


def _candidate_dirs() -> list[pathlib.Path]:
    """Return the config directories, installed share first, then the source tree's."""
    dirs = []
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(pathlib.Path(get_package_share_directory(PACKAGE)) / 'config')
    except Exception:  # noqa: B902 - no ament index, or the package is not installed
        pass
    dirs.append(pathlib.Path(__file__).resolve().parents[1] / 'config')
    return dirs


def config_dirs() -> list[pathlib.Path]:
    """Return the config directories that exist: installed share first, then the source tree."""
    return [d for d in _candidate_dirs() if d.is_dir()]


def config_path(name: str) -> str:
    """
    Return the path of config/<name>: installed share directory first, then the source tree.

    The one lookup of the package's data files. Raises FileNotFoundError naming both places
    when neither has it.
    """
    tried = []
    for d in _candidate_dirs():
        path = d / name
        tried.append(str(path))
        if path.is_file():
            return str(path)
    raise FileNotFoundError(f'config/{name} not found (looked in {", ".join(tried)})')


def resolve(path_or_name: str | None, default_name: str) -> str:
    """Return path_or_name if given (expanding ~), else config_path(default_name)."""
    if path_or_name:
        return os.path.expanduser(path_or_name)
    return config_path(default_name)


REVISION_FILE = 'REVISION'   # snake_common/REVISION: written into an sdist by setup.py


def source_revision() -> str | None:
    """
    Return the git revision of this code: 'abc123...' (plus ' (with uncommitted changes)').

    From git where the code runs from a clone of this package (its top level holds
    package.xml); else from snake_common/REVISION, which setup.py writes into an sdist; else
    None (e.g. an installed wheel built without it).
    """
    import subprocess
    root = pathlib.Path(__file__).resolve().parents[1]
    if (root / 'package.xml').is_file():
        try:
            def git(*args: str) -> str:
                return subprocess.run(['git', *args], cwd=root, capture_output=True,
                                      text=True, timeout=10, check=True).stdout.strip()
            if pathlib.Path(git('rev-parse', '--show-toplevel')).resolve() == root:
                rev = git('rev-parse', 'HEAD')
                if git('status', '--porcelain', '--untracked-files=no'):
                    rev += ' (with uncommitted changes)'
                return rev
        except (OSError, subprocess.SubprocessError):
            pass
    try:
        text = (pathlib.Path(__file__).resolve().parent / REVISION_FILE).read_text().strip()
    except OSError:
        return None
    return text or None
