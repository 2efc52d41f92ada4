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

"""Every module type-checks with mypy (setup.cfg [mypy]); in the cores every def is annotated."""

import configparser
import importlib.util
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The cores: the gait, the seek node's loop, the simulation's physics and the driver (no
# rclpy in any of them).
CORES = (
    'snake_gait.params', 'snake_gait.generator', 'snake_gait.serpenoid',
    'snake_gait.corrections', 'snake_gait.correction_modes', 'snake_gait.adaptive',
    'snake_common.joints', 'snake_common.validation', 'snake_common.quaternion',
    'snake_gait.commands', 'snake_gait.correction_tables', 'snake_common.resources',
    'snake_gait.loop', 'snake_seek.loop', 'snake_gait.registry', 'snake_common.renamed',
    'snake_common.fields',
    'snake_sim.physics.sim', 'snake_sim.physics.sensors', 'snake_sim.physics.ground',
    'snake_sim.physics.scene', 'snake_sim.physics.params', 'snake_sim.physics.loop',
    'snake_driver.protocols', 'snake_driver.link', 'snake_driver.calibration',
    'snake_driver.commands', 'snake_driver.loop',
)

needs_mypy = pytest.mark.skipif(importlib.util.find_spec('mypy') is None,
                                reason='mypy is not installed (requirements/test.txt has it; '
                                       'the compat venv does not)')


def _config():
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / 'setup.cfg')
    return cfg


def test_mypy_checks_every_module_and_the_cores_strictly():
    from lint_paths import PACKAGES
    cfg = _config()
    files = {f.strip() for f in cfg['mypy']['files'].replace('\n', ' ').split(',') if f.strip()}
    assert set(PACKAGES) <= files, sorted(set(PACKAGES) - files)     # every package, whole
    assert {'tools', 'bench'} <= files, files                          # and the scripts
    assert cfg['mypy'].getboolean('check_untyped_defs')
    wanted = set(CORES)
    strict = [s for s in cfg.sections() if s.startswith('mypy-')
              and cfg[s].getboolean('disallow_untyped_defs', False)]
    assert len(strict) == 1, strict
    modules = set(strict[0][len('mypy-'):].split(','))
    assert wanted <= modules, sorted(wanted - modules)
    for option in ('disallow_untyped_defs', 'disallow_incomplete_defs'):
        assert cfg[strict[0]].getboolean(option), f'{option} is off for the cores'
    # No module of ours is skipped (the sections that ignore errors are for none).
    skipped = {m for s in cfg.sections() if s.startswith('mypy-')
               and cfg[s].getboolean('ignore_errors', False)
               for m in s[len('mypy-'):].split(',')}
    assert not skipped, skipped


@needs_mypy
def test_the_cores_type_check():
    # The cache lives in .mypy_cache (git ignores it): a warm run takes about a second.
    proc = subprocess.run([sys.executable, '-m', 'mypy', '--config-file', 'setup.cfg',
                           '--cache-dir', str(ROOT / '.mypy_cache')],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
