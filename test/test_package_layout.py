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
The package layout: no import circles, and the launch helpers need no simulator.

Imports are read from the source (every import statement, including those inside
functions and under typing.TYPE_CHECKING), so a circle hidden behind a late import or in
the types only is found too.
"""

import ast
import pathlib
import subprocess
import sys

from lint_paths import PACKAGES, ROOT

SIM_ONLY = ('pybullet', 'snake_sim')


def module_name(path):
    rel = path.relative_to(ROOT).with_suffix('')
    parts = rel.parts[:-1] if rel.name == '__init__' else rel.parts
    return '.'.join(parts)


def modules():
    """Return {module: path} for every module of the tree's packages."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob('*.py')):
            out[module_name(path)] = path
    return out


def imports_of(path, known):
    """
    Return the modules of the tree that path imports (any nesting level).

    The imports under `if typing.TYPE_CHECKING:` count too: mypy reads them, and a circle
    through them is a circle of the types.
    """
    found = set()
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            # `from package import module` names a module; `from module import name` not
            names = [node.module] + [f'{node.module}.{a.name}' for a in node.names]
        else:
            continue
        found.update(n for n in names if n in known)
    return found


def import_graph():
    known = modules()
    return {m: imports_of(p, known) - {m} for m, p in known.items()}


def find_cycle(graph):
    """Return one import circle as a list of modules, or None."""
    state = {}

    def visit(m, stack):
        state[m] = 'open'
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 'open':
                return stack[stack.index(n):] + [n]
            if n not in state:
                cycle = visit(n, stack)
                if cycle:
                    return cycle
        stack.pop()
        state[m] = 'done'
        return None

    for m in sorted(graph):
        if m not in state:
            cycle = visit(m, [])
            if cycle:
                return cycle
    return None


def test_the_packages_are_found():
    assert {'snake_common', 'snake_description', 'snake_driver', 'snake_gait', 'snake_seek',
            'snake_sim'} <= set(PACKAGES)
    graph = import_graph()
    assert 'snake_sim.physics.sim' in graph
    assert 'snake_gait.adaptive' in graph['snake_gait.correction_modes']
    assert 'snake_gait.params' in graph['snake_gait.gaits']          # a type-only import


def test_no_import_circles():
    assert find_cycle(import_graph()) is None, ' -> '.join(find_cycle(import_graph()))


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({'a': {'b'}, 'b': {'c'}, 'c': {'a'}}) == ['a', 'b', 'c', 'a']
    assert find_cycle({'a': {'b'}, 'b': set()}) is None


def test_snake_sim_is_grouped_by_concern():
    # no flat modules left at snake_sim's top but the node and its message builders
    flat = sorted(p.name for p in (ROOT / 'snake_sim').glob('*.py'))
    assert flat == ['__init__.py', 'messages.py', 'sim_node.py']
    for sub in ('physics', 'evaluation', 'tuning', 'replay', 'cli', 'hil'):
        assert (ROOT / 'snake_sim' / sub / '__init__.py').is_file(), sub


def test_the_description_and_the_cores_need_no_simulator():
    graph = import_graph()
    for m in graph:
        if m.startswith(('snake_common', 'snake_description', 'snake_gait', 'snake_driver')):
            assert not any(n.startswith('snake_sim') for n in graph[m]), (m, graph[m])
    # and at run time: the launch helpers import neither pybullet nor snake_sim
    code = ('import sys; import snake_description.launch_support, snake_description.urdf; '
            'bad = [m for m in sys.modules if m.split(".")[0] in %r]; print(bad); '
            'sys.exit(1 if bad else 0)' % (SIM_ONLY,))
    r = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True,
                       timeout=60)
    if 'No module named' in r.stderr and "'launch" in r.stderr:
        import pytest
        pytest.skip('launch / launch_ros not importable here')
    assert r.returncode == 0, r.stdout + r.stderr


def test_module_name():
    assert module_name(ROOT / 'snake_sim' / 'physics' / 'sim.py') == 'snake_sim.physics.sim'
    assert module_name(ROOT / 'snake_sim' / '__init__.py') == 'snake_sim'
    assert isinstance(ROOT, pathlib.Path)


def _imported_by(module):
    code = (f'import sys; import {module}; print(sorted(m for m in sys.modules '
            "if m.startswith('snake_') or m in ('numpy', 'yaml')))")
    r = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True,
                       timeout=60, check=True)
    return set(ast.literal_eval(r.stdout.strip()))


def test_the_parameters_know_the_names_without_the_strategies():
    # params reads the name lists (snake_gait.registry), never the gaits or the modes; the
    # lists hold every built-in strategy.
    loaded = _imported_by('snake_gait.params')
    assert not loaded & {'snake_gait.gaits', 'snake_gait.correction_modes',
                         'snake_gait.adaptive', 'yaml'}, loaded
    from snake_gait import correction_modes, gaits, registry
    assert registry.gait_names() == tuple(gaits._GAITS)
    assert registry.correction_modes() == tuple(correction_modes._MODES)
    # the seek behaviour needs one limit of the gait, not its maths
    assert not _imported_by('snake_seek.behaviour') & {'numpy', 'yaml', 'snake_gait.params'}


# The arrows of docs/style.md's picture ("The layout"): package -> the packages it may import.
ALLOWED = {
    'snake_common': set(),
    'snake_gait': {'snake_common'},
    'snake_description': {'snake_common'},
    'snake_driver': {'snake_common', 'snake_gait'},
    'snake_seek': {'snake_common', 'snake_gait'},
    'snake_sim': {'snake_common', 'snake_gait', 'snake_description', 'snake_seek',
                  'snake_driver'},
}


def test_the_packages_import_only_along_the_arrows_of_the_picture():
    graph = import_graph()
    found = {}
    for m, deps in graph.items():
        a = m.split('.')[0]
        found.setdefault(a, set()).update(d.split('.')[0] for d in deps)
    for package, uses in found.items():
        assert uses - {package} <= ALLOWED[package], (package, sorted(uses - {package}))
    assert set(found) == set(ALLOWED)
