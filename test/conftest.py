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

"""Shared pytest set-up: DDS kept on loopback, and an in-process rclpy harness."""

import importlib.util
import os
import pathlib

_ROOT = pathlib.Path(__file__).resolve().parents[1]

# Before anything imports rclpy: DDS traffic never leaves this machine.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(_ROOT / 'config' / 'dds' /
                                                   'fastdds_loopback.xml')
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
# A domain of its own per test process, unless the caller chose one.
os.environ.setdefault('ROS_DOMAIN_ID', str(20 + os.getpid() % 70))
os.environ.setdefault('MPLBACKEND', 'Agg')

import pytest  # noqa: E402

# Node tests import rclpy and the message packages at the top; where ROS is absent they are
# skipped whole (a pure-Python machine still runs the core, sim and driver tests).
if importlib.util.find_spec('rclpy') is None:
    collect_ignore_glob = ['test_*node*.py', 'test_*_ros*.py']


def pytest_configure(config):
    for marker in ('flake8', 'pep257', 'copyright', 'xmllint', 'linter', 'ros', 'sim', 'slow'):
        config.addinivalue_line('markers', f'{marker}: {marker} tests')


@pytest.fixture(autouse=True)
def _signal_dispositions_kept():
    """
    Fail a test that leaves SIGINT or SIGTERM handled otherwise than it found them.

    Every later subprocess inherits an ignored signal: a SIGINT left ignored here made the
    snake-tune Ctrl-C tests of test_faults_signals hang in a clean-clone suite (the tool
    keeps an ignored signal ignored, as it should). The disposition is put back either way.
    """
    import signal
    before = {n: signal.getsignal(n) for n in (signal.SIGINT, signal.SIGTERM)}
    yield
    changed = {n: h for n, h in ((n, signal.getsignal(n)) for n in before) if h != before[n]}
    for n in changed:
        if before[n] is not None:
            signal.signal(n, before[n])
    assert not changed, ('this test left ' + ', '.join(
        f'{signal.Signals(n).name} = {h!r} (was {before[n]!r})' for n, h in changed.items()))


@pytest.fixture
def ros():
    """Yield a RosHarness: a private rclpy Context with its own executor."""
    harness_mod = pytest.importorskip('ros_harness')
    harness = harness_mod.RosHarness()
    try:
        yield harness
    finally:
        harness.close()


@pytest.fixture
def ssc32(tmp_path):
    """Yield (emulator, PtyPort): an SSC-32 emulator behind a real pseudo-terminal."""
    from emulators import PtyPort, Ssc32Emulator
    emu = Ssc32Emulator()
    port = PtyPort(emu, tmp_path / 'ttySSC32')
    yield emu, port
    port.close()
