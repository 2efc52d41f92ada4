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

"""sim_node's loop without ROS: pacing, the time mapping, the timeout, what is due when."""

import subprocess
import sys

import pytest

from snake_common.joints import joint_names
from snake_sim.physics import loop as sim_loop
from snake_sim.physics.loop import CLOCK, Clocks, GaitPresence, IMU, SimLoop, STATE
from snake_sim.physics.params import SimNodeSettings, SimParams

pytestmark = [pytest.mark.sim]
NAMES = joint_names(9)
S = 1_000_000_000


class FakeClocks:
    """Two clocks that move only when told (ns)."""

    def __init__(self, wall_ns=5 * S, node_ns=1_700_000_000 * S):
        self.wall = wall_ns
        self.node = node_ns

    def clocks(self):
        return Clocks(lambda: self.wall, lambda: self.node)

    def advance(self, dt_s):
        self.wall += int(round(dt_s * S))
        self.node += int(round(dt_s * S))


@pytest.fixture
def make():
    made = []

    def _make(clock=None, **settings):
        base = {'scene': 'flat', 'camera_enabled': False, 'real_time': False}
        base.update(settings)
        loop = SimLoop(SimParams(), SimNodeSettings(**base),
                       (clock or FakeClocks()).clocks())
        made.append(loop)
        return loop
    yield _make
    for loop in made:
        loop.close()


def kinds(out):
    return [p.kind for p in out.publications]


def test_lockstep_needs_publish_clock_and_the_running_loop_keeps_it(make):
    with pytest.raises(ValueError, match='needs publish_clock'):
        make(lockstep=True)
    loop = make(lockstep=True, publish_clock=True)
    with pytest.raises(ValueError, match='publish_clock must stay true'):
        loop.check_settings(SimNodeSettings(scene='flat', lockstep=True))


def test_real_time_steps_up_to_the_wall_clock_and_drops_a_long_backlog(make):
    clock = FakeClocks()
    loop = make(clock, real_time=True)
    dt = loop.params.dt_s
    clock.advance(0.1)
    out = loop.tick()
    assert loop.sim.step_count == int(0.1 / dt + 1e-9)
    # Stamps without publish_clock: the node clock, mapped from sim time through the anchor.
    state = next(p for p in out.publications if p.kind == STATE)
    assert state.stamp_ns == clock.node
    imu = [p for p in out.publications if p.kind == IMU]
    assert imu and all(p.stamp_ns == int(round(loop.node_time_of(p.data.t_s) * 1e9))
                       for p in imu)
    # A stall of 1 s: MAX_BACKLOG_S is caught up, the rest dropped, counted and said once.
    t0 = loop.sim.time_s
    clock.advance(1.0)
    out = loop.tick()
    assert loop.sim.time_s - t0 == pytest.approx(sim_loop.MAX_BACKLOG_S, abs=dt)
    assert loop.behind_s == pytest.approx(1.0 - sim_loop.MAX_BACKLOG_S, abs=dt)
    assert [line.text.split(' (')[0] for line in out.log] == [
        'the simulation cannot keep up with real time']
    clock.advance(1.0)
    assert loop.tick().log == []           # throttled: within BACKLOG_WARN_PERIOD_S
    assert loop.diagnostics()[:2] == ('warn', 'slower than real time')


def test_as_fast_as_possible_steps_a_batch_per_tick_with_the_clock_at_every_step(make):
    loop = make(publish_clock=True)
    out = loop.tick()
    steps = round(sim_loop.FAST_BATCH_S / loop.params.dt_s)
    assert loop.sim.step_count == steps
    clocks = [p.stamp_ns for p in out.publications if p.kind == CLOCK]
    assert clocks == [int(round(k * loop.params.dt_s * 1e9)) for k in range(1, steps + 1)]
    # At state_rate_hz (sim time), each at the first step at or after it is due (0, 0.02 s),
    # stamped with sim time.
    assert steps == 8                         # 240 Hz physics
    states = [p.stamp_ns for p in out.publications if p.kind == STATE]
    assert states == [clocks[0], clocks[4]]


def test_on_step_gets_each_physics_step_s_share_as_it_is_made(make):
    whole = make(publish_clock=True)
    stepped = make(publish_clock=True)
    shares = []
    stepped.on_step = lambda out: shares.append((stepped.sim.step_count, out.publications))
    for _ in range(3):
        want = whole.tick().publications
        assert stepped.tick().publications == []
        got = [p for _, pubs in shares for p in pubs]
        assert [(p.kind, p.stamp_ns) for p in got] == [(p.kind, p.stamp_ns) for p in want]
        # One share per step, made as the step is: its /clock is that step's sim time.
        assert all(pubs[0] == (CLOCK, int(round(n * stepped.params.dt_s * 1e9)), None)
                   for n, pubs in shares)
        shares.clear()


def test_the_command_age_maps_stamps_onto_sim_time(make):
    clock = FakeClocks()
    sim_owned = make(clock, publish_clock=True)
    for _ in range(6):
        sim_owned.tick()
    now = sim_owned.sim.time_s
    stamp = int(round((now - 0.1) * S))
    assert sim_owned.command_age(*divmod(stamp, S)) == pytest.approx(0.1, abs=1e-9)
    assert sim_owned.command_age(0, 0) == 0.0                   # no stamp: new
    assert sim_owned.command_age(*divmod(stamp - S, S)) == 0.0  # too far off: new
    real = make(clock, real_time=True)
    clock.advance(0.2)
    real.tick()
    # Real time: node time through the anchor, not "now".
    node_s = real.node_time_of(real.sim.time_s - 0.05)
    sec = int(node_s)
    nanosec = int(round((node_s - sec) * S))
    assert real.command_age(sec, nanosec) == pytest.approx(0.05, abs=1e-6)
    assert make(clock).command_age(sec, nanosec) == 0.0         # as fast as possible


def test_commands_are_followed_refused_and_held_when_they_stop(make):
    clock = FakeClocks()
    loop = make(clock, command_timeout_s=0.3)
    out = loop.command(['joint_1_yaw'], [float('nan')], [], 0, 0)
    assert loop.rejected == 1 and 'joint_commands rejected' in out.log[0].text
    assert loop.command(['joint_1_yaw'], [float('inf')], [], 0, 0).log == []   # throttled
    assert loop.command(['joint_1_yaw'], [0.5], [], 0, 0).log == []
    assert loop.received == 1
    for _ in range(10):
        loop.tick()
    assert loop.sim.joint_positions[0] == pytest.approx(0.5, abs=0.02)
    clock.advance(0.31)
    out = loop.tick()
    assert loop.holding and [line.text for line in out.log] == [
        'no joint_commands for 0.3 s: holding the pose']
    assert loop.diagnostics()[:2] == ('warn', 'no joint_commands: holding the pose')
    out = loop.command(['joint_1_yaw'], [0.2], [], 0, 0)
    assert not loop.holding and out.log[0].text == 'joint_commands again: following them'


def test_lockstep_waits_for_the_gait_then_advances_one_period_per_command(make):
    clock = FakeClocks()
    loop = make(clock, lockstep=True, publish_clock=True, lockstep_period_s=0.02,
                command_timeout_s=0.0)
    assert loop.awaiting_gait
    nobody = GaitPresence(0, 0, 0)
    gait = GaitPresence(1, 1, 1)
    assert loop.tick(nobody).publications == [] and loop.sim.step_count == 0
    loop.tick(gait)                            # matched now: settles LOCKSTEP_SETTLE_S first
    assert loop.sim.step_count == 0
    clock.advance(sim_loop.LOCKSTEP_SETTLE_S)
    out = loop.tick(gait)
    assert out.clock_after_gap and loop.lock.periods == 1 and not loop.awaiting_gait
    assert CLOCK not in kinds(out)             # the clock waits for its gap
    assert loop.clock_timer().publications == [(CLOCK, 20_000_000, None)]
    assert loop.clock_timer().publications == []
    # Every physics step up to the period's end: 4 at 240 Hz (0.0167 s), the clock at 0.02 s.
    assert loop.sim.step_count == 4
    # A command of the current period opens the next; a late one moves no time.
    out = loop.command(['joint_1_yaw'], [0.1], [], 0, 20_000_000)
    assert out.clock_after_gap and loop.lock.periods == 2
    out = loop.command(['joint_1_yaw'], [0.2], [], 0, 20_000_000)
    assert not out.clock_after_gap and loop.lock.late == 1 and out.publications == []
    # While it waits: the clock again every LOCKSTEP_REPUBLISH_S, one stall warning.
    loop.clock_timer()
    clock.advance(sim_loop.LOCKSTEP_REPUBLISH_S)
    assert kinds(loop.tick()) == [CLOCK]
    clock.advance(sim_loop.LOCKSTEP_WARN_S)
    warned = [line.text for line in loop.tick().log]
    assert len(warned) == 1 and 'no joint_commands for this period' in warned[0]
    assert loop.tick().log == []


class Follower:
    """A command path that remembers what it was given: (t_s, positions, now_s)."""

    active = False

    def __init__(self, real):
        self.real = real
        self.calls = []

    def command(self, t_s, positions, velocities=None, index=None, now_s=None):
        self.calls.append((t_s, list(positions), now_s))
        self.real.command(t_s, positions, velocities, index, now_s)
        self.active = True

    def targets(self, t_s):
        return self.real.targets(t_s)


def test_a_lockstep_command_arrives_at_its_clock_and_a_held_one_keeps_its_own_time(make):
    loop = make(lockstep=True, publish_clock=True, lockstep_period_s=0.02,
                command_timeout_s=0.0)
    loop.follower = Follower(loop.follower)
    loop.tick()                                # the first period (no graph: the gait is there)
    loop.clock_timer()
    # 4 physics steps (0.0167 s) made, the clock at 0.02 s: the command arrives then, and
    # is for its stamp's integer nanoseconds.
    stamp = 20_000_000
    assert loop.sim.time_s < 0.02
    loop.command(['joint_1_yaw'], [0.0], [0.0], 0, stamp)
    assert loop.follower.calls[-1] == (stamp * 1e-9, [0.0], 0.02)
    # The same held position every tick (the gait at rest): each at its own time.
    for k in (2, 3):
        loop.clock_timer()
        loop.command(['joint_1_yaw'], [0.0], [0.0], 0, k * stamp)
        assert loop.follower.calls[-1][0] == k * stamp * 1e-9
    # The same positions with a velocity again: re-sent, followed from its first copy.
    for k in (4, 5):
        loop.clock_timer()
        loop.command(['joint_1_yaw'], [0.1], [1.0], 0, k * stamp)
    assert [c[0] for c in loop.follower.calls[-2:]] == [4 * stamp * 1e-9] * 2


def test_behind_a_serial_line_each_step_drives_the_boards_mean_over_it(make, tmp_path):
    # The board's pulse edges fall between the physics steps: each step drives the servos
    # with the board's mean output over it (SimulatedBoard.step_targets), as the in-process
    # path's BoardActuation does, not with the pulse at the step's start (a width that
    # seemed to come up to a step late at some edges, in a pattern locked to the gait).
    from snake_driver.protocols import make_protocol
    clock = FakeClocks()
    loop = make(clock, real_time=True, serial_port=str(tmp_path / 'tty'),
                serial_protocol='ssc32')
    bridge = loop.open_serial_line()
    board = bridge.board
    j1 = loop.index[board.calibration.names[0]]
    ch = board.calibration.channels[0]
    proto = make_protocol('ssc32')
    board.feed(proto.encode_move([(ch, 1500.0)], None), 0.0)
    board.feed(proto.encode_move([(ch, 1900.0)], 100.0), 0.5)
    dt = loop.params.dt_s
    clock.advance(0.5)
    loop.tick()
    got, expect = [], []
    for _ in range(int(round(0.12 / dt))):
        t = loop.sim.time_s - loop.sim_at_wall0_s
        clock.advance(dt)
        loop.tick()
        got.append(loop.sim.joint_targets[j1])
        expect.append(board.step_targets(t, dt)[0])
    assert got == pytest.approx(expect, abs=1e-12)
    # Some step holds a pulse edge: its target lies strictly between the widths before and
    # after it, which sampling at the steps' starts never gives.
    widths = {round(board.joint_targets(0.5 + k * 0.02 + 0.001)[0], 9) for k in range(7)}
    assert len(widths) > 2 and any(round(g, 9) not in widths for g in got), got


def test_the_loop_imports_no_rclpy():
    code = ('import sys; import snake_sim.physics.loop; '
            "sys.exit('rclpy' in sys.modules)")
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0
