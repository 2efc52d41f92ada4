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
Parameters declared once: the docs tables, the descriptors and the validation agree.

The README and docs tables are generated from the field metadata (tools/param_tables.py):
a hand edit or a new field without `--write` fails here. Every node's declared parameters
are exactly its metadata (and the old names it still accepts), with the descriptor the
metadata states; the validation refuses what the metadata's range excludes.
"""

import gc
import importlib.util
import math
import pathlib

import pytest

from snake_common.fields import dep, field, validate
from snake_gait.params import GaitParams

ROOT = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location('param_tables', ROOT / 'tools/param_tables.py')
param_tables = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(param_tables)


@pytest.fixture(autouse=True)
def _collect_garbage():
    """Free the nodes' rcl handles in this process (see test_driver_lifecycle_node.py)."""
    yield
    gc.collect()


def test_readme_and_docs_tables_match_the_metadata():
    stale, _ = param_tables.drift()
    assert stale == [], ('tables differ from the field metadata: run python '
                         f'tools/param_tables.py --write ({stale})')


def test_check_fails_when_a_table_drifts(tmp_path):
    for rel in param_tables.FILES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text((ROOT / rel).read_text())
    readme = tmp_path / 'README.md'
    readme.write_text(readme.read_text().replace('| `kn` | double | 1.0 |',
                                                 '| `kn` | double | 2.0 |'))
    stale, _ = param_tables.drift(tmp_path)
    assert stale == [('README.md', 'gait_node')]


@pytest.mark.parametrize('node', sorted(param_tables.NODES))
def test_every_field_of_a_node_dataclass_carries_metadata(node):
    import dataclasses
    for cls in param_tables.NODES[node][0]:
        bare = [f.name for f in dataclasses.fields(cls) if 'spec' not in f.metadata]
        assert bare == [], f'{cls.__name__}: declare {bare} with snake_common.fields.field()'


def test_the_table_states_the_dependent_bounds():
    table = param_tables.node_table('gait_node')
    assert '| `kn` | double | 1.0 | waves | (0, n_segments / 2] |' in table
    assert '| `alpha` | double | 0.5236 | rad | [0, joint_limit_rad] |' in table
    assert '| `correction_gain` |' in table and '| `g` |' not in table


def test_a_dependent_bound_is_validated_against_the_other_field():
    with pytest.raises(ValueError) as err:
        GaitParams(n_segments=6, kn=3.5)
    text = str(err.value)
    assert text.startswith('kn = 3.5 is not allowed: it must be in (0, 3]')
    assert 'n_segments / 2' in text
    GaitParams(n_segments=64, kn=32.0)          # the widest valid value: the descriptor's
    with pytest.raises(ValueError, match=r'alpha = 1.0 is not allowed: it must be in '
                                         r'\[0, 0.8\] rad'):
        GaitParams(alpha=1.0, joint_limit_rad=0.8)


def test_a_new_field_is_one_line():
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class Params:
        n: int = field(4, 'count', '', 1, 10)
        width_m: float = field(0.5, 'width', 'm', 0.0, dep('n / 2', 5.0), low_open=True)
        mode: str = field('a', 'mode', choices=('a', 'b'))

        def __post_init__(self):
            validate(self)

    assert Params(n=2, width_m=1.0).width_m == 1.0
    with pytest.raises(ValueError, match=r'width_m = 1.5 is not allowed: it must be in '
                                         r'\(0, 1\] m \(\(0, n / 2\]\)'):
        Params(n=2, width_m=1.5)
    with pytest.raises(ValueError, match=r"mode = 'c' is not allowed: it must be one of"):
        Params(mode='c')
    with pytest.raises(ValueError, match=r'n = 2.0 is not allowed: it must be an integer'):
        Params(n=2.0)
    with pytest.raises(ValueError, match='finite'):
        Params(width_m=math.nan)


# -- the nodes ----------------------------------------------------------------------------

rclpy = pytest.importorskip('rclpy')
from rcl_interfaces.msg import ParameterType  # noqa: E402, I100 (after the skip)
from rclpy.parameter import Parameter  # noqa: E402, I100 (after the skip)

# Parameters rclpy declares on every node.
RCLPY_OWN = {'use_sim_time', 'start_type_description_service'}


def _make(node, ros, tmp_path):
    if node == 'gait_node':
        from snake_gait.gait_node import GaitNode
        return GaitNode(context=ros.context)
    if node == 'teleop_node':
        from snake_gait.teleop_node import TeleopNode
        return TeleopNode(context=ros.context)
    if node == 'sim_node':
        from snake_sim.sim_node import SimNode
        return SimNode(context=ros.context, parameter_overrides=[
            Parameter('scene', value='flat'), Parameter('camera_enabled', value=False),
            Parameter('real_time', value=False)])
    if node == 'target_node':
        from snake_seek.target_node import TargetNode
        return TargetNode(context=ros.context)
    if node == 'seek_node':
        from snake_seek.seek_node import SeekNode
        return SeekNode(context=ros.context)
    from snake_driver.driver_node import DriverNode
    return DriverNode(context=ros.context, parameter_overrides=[
        Parameter('autostart', value=False), Parameter('port', value=str(tmp_path / 'x'))])


@pytest.mark.parametrize('node', sorted(param_tables.NODES))
def test_a_node_declares_exactly_its_metadata(node, ros, tmp_path):
    n = ros.add(_make(node, ros, tmp_path))
    fields = param_tables.node_fields(node)
    new = {name for name, _, _ in fields}
    declared = set(n._parameters) - RCLPY_OWN
    assert declared - new == set(), 'declared outside the metadata'
    assert new - declared == set(), 'in the metadata but not declared'
    for name, f, s in fields:
        d = n.describe_parameters([name])[0]
        assert d.read_only == s.read_only, name
        assert s.description in d.description, name
        if s.unit:
            assert f'[{s.unit}]' in d.description, name
        if s.dependent:
            assert s.range_doc() in d.description, name
        low, high = s.low_value, s.high_value
        if low is None or high is None or d.type in (ParameterType.PARAMETER_BOOL,
                                                     ParameterType.PARAMETER_STRING):
            assert not d.floating_point_range and not d.integer_range, name
        elif d.type == ParameterType.PARAMETER_INTEGER:
            r = d.integer_range[0]
            assert (r.from_value, r.to_value) == (low, high), name
        else:
            r = d.floating_point_range[0]
            assert (r.from_value, r.to_value) == pytest.approx((low, high)), name


def test_gait_node_descriptor_carries_the_widest_range_and_validation_the_dependent_one(ros):
    from snake_gait.gait_node import GaitNode
    n = ros.add(GaitNode(context=ros.context))
    d = n.describe_parameters(['kn'])[0]
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == \
        (0.0, 32.0)
    assert 'range (0, n_segments / 2]' in d.description
    result = n.set_parameters([Parameter('kn', value=5.0)])[0]   # in the descriptor's range
    assert not result.successful
    assert result.reason.startswith('kn = 5.0 is not allowed: it must be in (0, 4.5]')
