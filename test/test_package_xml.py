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

"""package.xml lists every package the code imports, and nothing it does not use."""

import ast
import pathlib
import sys
import xml.etree.ElementTree as ET

from lint_paths import PACKAGES

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The package's own modules, and the test folder's helper modules and packages.
OURS = set(PACKAGES) | {
    p.stem if p.suffix == '.py' else p.name for p in (ROOT / 'test').rglob('*')
    if p.suffix == '.py' or p.is_dir()}
# Python modules whose rosdep key has another name.
ROSDEP_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
               'serial': 'python3-serial', 'cv2': 'python3-opencv',
               'matplotlib': 'python3-matplotlib', 'pybullet': 'python3-pybullet-pip',
               'pybullet_data': 'python3-pybullet-pip',
               'pybullet_utils': 'python3-pybullet-pip', 'pytest': 'python3-pytest',
               'hypothesis': 'python3-hypothesis', 'tf2_ros': 'tf2_ros_py',
               'rosbags': 'python3-rosbags-pip'}
# No rosdep key: package.xml says how to install it instead.
DOCUMENTED = {'av': 'pip install av', 'websocket': 'pip install websocket-client'}


def _imports(folders):
    out = {}
    for folder in folders:
        for path in (ROOT / folder).rglob('*.py'):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    out.setdefault(name.split('.')[0], path.relative_to(ROOT))
    return {m: p for m, p in out.items()
            if m not in sys.stdlib_module_names and m not in OURS}


def _depends(*tags):
    root = ET.parse(ROOT / 'package.xml').getroot()
    return {e.text.strip() for tag in tags for e in root.iter(tag)}


def test_every_import_is_a_dependency():
    text = (ROOT / 'package.xml').read_text()
    run = _depends('exec_depend', 'depend')
    for module, where in _imports([*PACKAGES, 'launch']).items():
        if module in DOCUMENTED:
            assert DOCUMENTED[module] in text, f'{module} ({where}): say how to install it'
            continue
        key = ROSDEP_KEYS.get(module, module)
        assert key in run, f'{module} (imported by {where}) is not an exec_depend ({key})'
    everything = run | _depends('test_depend')
    for module, where in _imports(['test']).items():
        if module not in DOCUMENTED:
            key = ROSDEP_KEYS.get(module, module)
            assert key in everything, f'{module} (imported by {where}) is not a depend'


def test_every_ros_message_package_listed_is_used():
    used = set(_imports([*PACKAGES, 'launch', 'test']))
    for dep in _depends('exec_depend'):
        if dep.endswith('_msgs'):
            assert dep in used, f'{dep} is listed in package.xml but nothing imports it'


def test_rosbags_comes_through_its_rosdep_key_and_no_node_imports_it_at_start():
    # rosdep's python3-rosbags-pip (rosdistro's python.yaml, since 2023) installs it; the
    # nodes must start without it (only bag readers and writers import it).
    assert 'python3-rosbags-pip' in _depends('exec_depend')
    assert 'no rosdep key' not in (ROOT / 'package.xml').read_text()
    assert 'no rosdep key' not in (ROOT / 'README.md').read_text()
    for path in (ROOT / 'snake_sim').rglob('*.py'):
        top = [n for n in ast.parse(path.read_text()).body
               if isinstance(n, (ast.Import, ast.ImportFrom))]
        names = [a.name for n in top if isinstance(n, ast.Import) for a in n.names]
        names += [n.module for n in top if isinstance(n, ast.ImportFrom) and n.module]
        if any(m.split('.')[0] == 'rosbags' for m in names):
            assert path.parent.name == 'replay', f'{path} imports rosbags at start'
