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
snake_sim.replay.runner: real rosbag2 files (MCAP and sqlite3) replayed into gait and simulation.

The bags are written with rosbags, as `ros2 bag record` would store them; the replays run
in PyBullet DIRECT mode without camera. The write_bag / joy / joint_state helpers are also
used by test_replay_cli.py.
"""

import math

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams
from snake_sim.physics.params import SimParams
from snake_sim.replay import runner as replay

STORE = get_typestore(Stores.ROS2_JAZZY)
JOY = 'sensor_msgs/msg/Joy'
JS = 'sensor_msgs/msg/JointState'
# Receive times far from 0, header stamps at 0: the replay must go by receive time.
T0_NS = 1_760_000_000 * 10**9
FLAT = SimParams(objects=())
ALPHA_41 = math.radians(41.0)
FAST = {'omega_accel_rad_s2': 10.0, 'alpha_rate_rad_s': 2.0}
# game_controller.yaml: deadman LB = button 9, left stick Y = axis 1, X/Square = button 2.
DEADMAN, STICK_Y, HEAD_CORRECTION_BUTTON = 9, 1, 2


def header():
    """Return a Header stamped 0: the replay must not look at stamps."""
    t = STORE.types
    return t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                                    frame_id='')


def joy(stick_y=0.0, deadman=False, buttons=()):
    """Return a Joy message of the game_controller layout (6 axes, 15 buttons)."""
    axes = [0.0] * 6
    axes[STICK_Y] = stick_y
    b = [0] * 15
    if deadman:
        b[DEADMAN] = 1
    for i in buttons:
        b[i] = 1
    return STORE.types[JOY](header=header(), axes=np.array(axes, dtype=np.float32),
                            buttons=np.array(b, dtype=np.int32))


def joint_state(names, positions, velocities=()):
    """Return a JointState message (gait/command or joint_commands)."""
    return STORE.types[JS](header=header(), name=list(names),
                           position=np.array(positions, dtype=float),
                           velocity=np.array(velocities, dtype=float), effort=np.zeros(0))


def write_bag(path, entries, storage='mcap'):
    """Write entries [(topic, msgtype, receive time s, message)] as a rosbag2 at path."""
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    try:
        writer = Writer(path, version=9, storage_plugin=plugin)
    except TypeError:  # rosbags < 0.11 takes no version argument
        writer = Writer(path, storage_plugin=plugin)
    conns = {}
    with writer:
        for topic, msgtype, t_s, msg in sorted(entries, key=lambda e: e[2]):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=STORE)
            writer.write(conns[topic], T0_NS + int(round(t_s * 1e9)),
                         STORE.serialize_cdr(msg, msgtype))
    return path


def gait_command_entries(topic='/snake/gait/command', omega=3.9, seconds=5.0, rate_hz=20.0):
    """Return omega (and alpha 41 deg) commands at rate_hz for seconds, then nothing."""
    return [(topic, JS, k / rate_hz, joint_state(['omega', 'alpha'], [omega, ALPHA_41]))
            for k in range(int(seconds * rate_hz))]


def recorded_joint_commands(seconds=6.0, rate_hz=50.0, topic='/snake/joint_commands'):
    """Return joint_commands of a GaitGenerator run (omega 3.9, alpha 41 deg) at rate_hz."""
    gen = GaitGenerator(GaitParams(omega=3.9, alpha=ALPHA_41, **FAST))
    out = []
    for k in range(int(seconds * rate_hz)):
        o = gen.step(1.0 / rate_hz)
        out.append((topic, JS, k / rate_hz, joint_state(o.names, o.positions, o.velocities)))
    return out


def com_x_at(result, t_s):
    """Return the x of the body's centre of mass at sim time t_s, m."""
    s = result.episode.series
    return float(s['com_xy'][min(np.searchsorted(s['t'], t_s), len(s['t']) - 1), 0])


def travel(result, t0_s, t1_s):
    """Return how far the centre of mass moved from t0_s to t1_s, m."""
    s = result.episode.series
    i0, i1 = (min(np.searchsorted(s['t'], t), len(s['t']) - 1) for t in (t0_s, t1_s))
    return float(np.hypot(*(s['com_xy'][i1] - s['com_xy'][i0])))


# -- detection --------------------------------------------------------------------------------

@pytest.mark.parametrize('topic, msgtype, kind', [
    ('/snake/joy', JOY, 'joy'),
    ('/joy', JOY, 'joy'),
    ('/snake/gait/command', JS, 'gait_command'),
    ('/gait/command', JS, 'gait_command'),
    ('/robot2/snake/joint_commands', JS, 'joint_commands'),
    ('/joint_commands', JS, 'joint_commands'),
    ('/snake/joint_states', JS, None),
    ('/snake/command', JS, None),
    ('/snake/gait/command', 'geometry_msgs/msg/Twist', None),
    ('/snake/joint_commands/extra', JS, None),
])
def test_kind_of_reads_type_and_the_last_components_of_the_name(topic, msgtype, kind):
    assert replay.kind_of(topic, msgtype) == kind


def test_choose_topic_prefers_joint_commands_then_gait_command_then_joy():
    topics = {'/snake/joy': JOY, '/snake/gait/command': JS, '/snake/joint_commands': JS,
              '/snake/joint_states': JS}
    topic, kind, others = replay.choose_topic(topics)
    assert (topic, kind) == ('/snake/joint_commands', 'joint_commands')
    assert dict(others) == {'/snake/joy': 'joy', '/snake/gait/command': 'gait_command'}
    del topics['/snake/joint_commands']
    assert replay.choose_topic(topics)[:2] == ('/snake/gait/command', 'gait_command')
    assert replay.choose_topic(topics, kind='joy')[:2] == ('/snake/joy', 'joy')
    assert replay.choose_topic(topics, topic='snake/joy')[:2] == ('/snake/joy', 'joy')
    # A JointState topic of any name, when told what it is.
    assert replay.choose_topic(topics, topic='/snake/joint_states', kind='joint_commands')[:2] \
        == ('/snake/joint_states', 'joint_commands')


@pytest.mark.parametrize('topics, topic, kind, text', [
    ({'/snake/odom': 'nav_msgs/msg/Odometry'}, None, None,
     'no joy, gait/command or joint_commands topic to replay (the bag has /snake/odom'),
    ({'/snake/joy': JOY}, None, 'gait_command', 'no gait/command topic'),
    ({'/a/gait/command': JS, '/b/gait/command': JS}, None, None,
     'several gait/command topics (/a/gait/command, /b/gait/command): choose one with --topic'),
    ({'/snake/joy': JOY}, '/snake/nope', None, 'topic /snake/nope is not in the bag'),
    ({'/snake/joint_states': JS}, '/snake/joint_states', None, 'give --kind'),
    ({'/snake/joy': JOY}, '/snake/joy', 'joint_commands', 'needs sensor_msgs/msg/JointState'),
])
def test_choose_topic_explains_what_is_wrong(topics, topic, kind, text):
    with pytest.raises(replay.BagError) as e:
        replay.choose_topic(topics, topic, kind)
    assert text in str(e.value)
    assert '\n' not in str(e.value)


# -- reading ----------------------------------------------------------------------------------

@pytest.mark.parametrize('storage, suffix', [('mcap', '.mcap'), ('sqlite3', '.db3')])
def test_read_bag_both_storages_folder_or_file_by_receive_time(tmp_path, storage, suffix):
    entries = gait_command_entries('/gait/command', seconds=1.0, rate_hz=10.0)
    entries.append(('/snake/odom', 'nav_msgs/msg/Odometry', 0.05,
                    STORE.types['nav_msgs/msg/Odometry'](
                        header=header(), child_frame_id='base_link',
                        pose=STORE.types['geometry_msgs/msg/PoseWithCovariance'](
                            pose=STORE.types['geometry_msgs/msg/Pose'](
                                position=STORE.types['geometry_msgs/msg/Point'](x=0, y=0, z=0),
                                orientation=STORE.types['geometry_msgs/msg/Quaternion'](
                                    x=0, y=0, z=0, w=1)), covariance=np.zeros(36)),
                        twist=STORE.types['geometry_msgs/msg/TwistWithCovariance'](
                            twist=STORE.types['geometry_msgs/msg/Twist'](
                                linear=STORE.types['geometry_msgs/msg/Vector3'](x=0, y=0, z=0),
                                angular=STORE.types['geometry_msgs/msg/Vector3'](x=0, y=0,
                                                                                 z=0)),
                            covariance=np.zeros(36)))))
    bag = write_bag(tmp_path / 'bag', entries, storage)
    files = list(bag.glob('*' + suffix))
    for path in (bag, files[0]):
        rec = replay.read_bag(path)
        assert rec.storage == storage
        assert (rec.topic, rec.kind) == ('/gait/command', 'gait_command')
        assert len(rec.messages) == 10
        assert rec.times_s[0] == 0.0 and rec.times_s[-1] == pytest.approx(0.9)
        assert rec.messages[0].names == ('omega', 'alpha')
        assert rec.messages[0].positions == pytest.approx((3.9, ALPHA_41))
        assert rec.topics['/snake/odom'] == 'nav_msgs/msg/Odometry'


def test_load_teleop_params_by_name_or_path(tmp_path):
    gc = replay.load_teleop_params('game_controller')
    assert (gc.enable_button, gc.axis_omega, gc.head_correction_button) == (9, 1, 2)
    assert replay.load_teleop_params('ps4').gait_button == 2
    own = tmp_path / 'pad.yaml'
    own.write_text('/**/teleop_node:\n  ros__parameters:\n    enable_button: 0\n'
                   '    axis_omega: 4\n    scale_omega_rad_s: 1.5\n    gait_node: gait\n')
    p = replay.load_teleop_params(str(own))
    assert (p.enable_button, p.axis_omega, p.scale_omega_rad_s) == (0, 4, 1.5)
    own.write_text('/**/teleop_node:\n  ros__parameters:\n    deadzone: 1.5\n')
    with pytest.raises(ValueError, match='deadzone = 1.5'):
        replay.load_teleop_params(str(own))
    with pytest.raises(ValueError, match='neither one of game_controller, xbox, ps4'):
        replay.load_teleop_params('n64')


# -- the drivers, without the simulation --------------------------------------------------------

def _recording(kind, times, messages, topic='/snake/x'):
    msgtype = JOY if kind == 'joy' else JS
    return replay.Recording('mem', 'mcap', topic, msgtype, kind, tuple(times), tuple(messages),
                            {topic: msgtype})


def _run(driver, seconds, dt=0.02):
    """Tick driver (gait_node's loop) for seconds; return [(t, omega target, live omega)]."""
    out = []
    for k in range(int(round(seconds / dt))):
        o = driver.tick(int(round(k * dt * 1e9))).output
        out.append((k * dt, driver.targets['omega'], o.omega))
    return out


def _sim_loop(n_segments=3, extrapolation_s=0.05, box=None):
    """Return sim_node's loop as the joint_commands replay runs it (sim-owned time)."""
    import time
    from snake_sim.physics.loop import Clocks, SimLoop
    from snake_sim.physics.params import SimNodeSettings
    box = {'clock_ns': 0} if box is None else box
    settings = SimNodeSettings(real_time=False, publish_clock=True, camera_enabled=False,
                               command_extrapolation_s=extrapolation_s)
    return SimLoop(SimParams(n_segments=n_segments, objects=()), settings,
                   Clocks(time.monotonic_ns, lambda: box['clock_ns']))


def _targets(sim_loop, names, t_s):
    pos, _vel = sim_loop.follower.targets(t_s)
    return [float(pos[sim_loop.index[n]]) for n in names]


def _omega_target_at(trace, t_s):
    return next(target for t, target, _ in trace if t >= t_s - 1e-9)


def test_gait_command_driver_watchdog_stops_half_a_second_after_the_last_command():
    times = [k * 0.05 for k in range(40)]                                  # 0 .. 1.95 s
    rec = _recording('gait_command', times,
                     [replay.JointMessage(('omega',), (3.0,), ())] * 40)
    stats = replay.ReplayStats(40)
    trace = _run(replay.GaitCommandDriver(rec, GaitParams(), stats, start_offset_s=1.0), 5.0)
    assert _omega_target_at(trace, 0.98) == 0.0          # before the offset: nothing yet
    assert _omega_target_at(trace, 1.0) == 3.0
    assert _omega_target_at(trace, 3.4) == 3.0           # last command at 2.95 s
    assert _omega_target_at(trace, 3.5) == 0.0
    assert stats.watchdog_stops_s == [pytest.approx(3.46, abs=0.021)]
    assert trace[-1][2] == 0.0                           # the live omega ramped down
    assert stats.used == 40


def test_joy_driver_deadman_release_watchdog_and_mode_button():
    p = replay.load_teleop_params('game_controller')
    msgs, times = [], []

    def add(t0, t1, **kw):
        for k in range(int(round((t1 - t0) * 20))):
            times.append(t0 + k * 0.05)
            msgs.append(replay.JoyMessage(*_plain_joy(**kw)))
    add(0.0, 1.0, stick_y=1.0)                           # stick forward, no deadman
    add(1.0, 2.0, stick_y=1.0, deadman=True)             # drive
    add(2.0, 2.5, stick_y=1.0)                           # release
    add(2.5, 3.0, stick_y=0.5, deadman=True, buttons=(HEAD_CORRECTION_BUTTON,))
    # then silence while "driving": teleop's joy_timeout_s (0.5 s) stops the snake
    stats = replay.ReplayStats(len(msgs))
    driver = replay.JoyDriver(_recording('joy', times, msgs), GaitParams(), p, stats)
    trace = _run(driver, 4.0)
    assert _omega_target_at(trace, 0.9) == 0.0
    assert _omega_target_at(trace, 1.5) == pytest.approx(p.scale_omega_rad_s)
    assert _omega_target_at(trace, 2.2) == 0.0
    assert _omega_target_at(trace, 2.8) == pytest.approx(
        p.scale_omega_rad_s * (0.5 - p.deadzone) / (1.0 - p.deadzone))
    assert _omega_target_at(trace, 3.7) == 0.0
    assert stats.warnings['joy_timeout'] == 1
    assert driver.params.head_correction == 'kinematic'      # off -> kinematic, once
    assert stats.mode_changes == [{'t_s': 2.5, 'field': 'head_correction', 'from': 'off',
                                   'to': 'kinematic'}]


def _plain_joy(stick_y=0.0, deadman=False, buttons=()):
    m = joy(stick_y, deadman, buttons)
    return tuple(float(a) for a in m.axes), tuple(int(b) for b in m.buttons)


def test_drivers_skip_and_count_bad_messages():
    nan = math.nan
    rec = _recording('gait_command', [0.0, 0.1, 0.2, 0.3, 0.4], [
        replay.JointMessage(('omega',), (nan,), ()),
        replay.JointMessage(('omega', 'alpha'), (1.0,), ()),
        replay.JointMessage(('omega', 'speed'), (2.0, 9.0), ()),
        replay.JointMessage(('omega',), (math.inf,), ()),
        replay.JointMessage(('gamma',), (0.1,), ())])
    warned = []
    stats = replay.ReplayStats(5, warn=warned.append)
    driver = replay.GaitCommandDriver(rec, GaitParams(), stats)
    _run(driver, 0.6)
    assert stats.skipped == {'non_finite': 2, 'malformed': 1}
    assert stats.used == 2 and stats.warnings['unknown_names'] == 1
    assert driver.targets['omega'] == 2.0 and driver.targets['gamma'] == 0.1
    assert len(warned) == 3 and 'skipped' in warned[0]      # first of each kind only

    names = ('joint_1_yaw', 'joint_2_yaw')
    rec = _recording('joint_commands', [0.0, 0.1, 0.2, 0.3, 0.4], [
        replay.JointMessage(names, (0.1, nan), ()),
        replay.JointMessage(names, (0.1,), ()),
        replay.JointMessage(('joint_9_yaw',), (0.1,), ()),
        replay.JointMessage(names, (0.1, 0.2), (1.0,)),
        replay.JointMessage(names, (0.3, -0.2), ())])
    stats = replay.ReplayStats(5)
    jd = replay.JointCommandDriver(rec, stats)
    sim_loop = _sim_loop(n_segments=3)
    try:
        for k in range(30):
            jd.deliver(sim_loop, k * 0.02)
        assert stats.skipped == {'non_finite': 1, 'wrong_lengths': 2, 'unknown_names': 1}
        assert stats.used == 1 and sim_loop.rejected == 4 and sim_loop.received == 1
        # held (extrapolation over); unnamed joint straight
        assert _targets(sim_loop, ('joint_1_yaw', 'joint_2_yaw', 'joint_1_pitch'), 0.6) == \
            pytest.approx([0.3, -0.2, 0.0])
    finally:
        sim_loop.close()


def test_joint_command_driver_follows_the_velocity_briefly_then_holds():
    rec = _recording('joint_commands', [0.0], [
        replay.JointMessage(('joint_1_yaw',), (0.2,), (1.0,))])
    sim_loop = _sim_loop(n_segments=2, extrapolation_s=0.05)
    try:
        replay.JointCommandDriver(rec, replay.ReplayStats(1)).deliver(sim_loop, 0.0)
        pos = [_targets(sim_loop, ('joint_1_yaw',), k * 0.01)[0] for k in range(10)]
    finally:
        sim_loop.close()
    assert pos[0] == pytest.approx(0.2)
    assert pos[3] == pytest.approx(0.23)
    assert pos[5:] == pytest.approx([0.25] * 5)


def test_steady_stretch_finds_the_longest_constant_part_with_motion():
    t = np.arange(0.0, 10.0, 0.1)
    omega = np.where(t < 1.0, t, 1.0)                   # ramp, then steady to 4 s
    omega = np.where(t >= 4.0, 2.0, omega)              # a shorter steady part
    omega = np.where(t >= 6.0, 0.0, omega)              # stopped: longest, but no motion
    alpha = np.full(t.size, 0.5)
    i0, i1 = replay.steady_stretch(t, omega, alpha)
    assert (t[i0], t[i1]) == pytest.approx((1.0, 3.9))
    assert replay.steady_stretch(t, np.zeros(t.size), alpha) is None
    assert replay.steady_stretch(t, np.full(t.size, np.nan), alpha) is None


def test_infer_n_segments_from_joint_names():
    rec = _recording('joint_commands', [0.0], [
        replay.JointMessage(('joint_1_yaw', 'joint_6_pitch'), (0.0, 0.0), ())])
    assert replay.infer_n_segments(rec) == 7


# -- replays into the simulation -----------------------------------------------------------------

@pytest.mark.sim
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_gait_command_bag_moves_the_snake_then_the_watchdog_stops_it(tmp_path, storage):
    bag = write_bag(tmp_path / 'bag', gait_command_entries(seconds=5.0), storage)
    rec = replay.read_bag(bag)
    res = replay.run_replay(rec, GaitParams(**FAST), FLAT, tail_s=3.0)
    assert res.episode.duration_s == pytest.approx(7.95)
    assert travel(res, 0.0, 5.0) > 0.8                        # about 0.4 m/s once up to speed
    assert com_x_at(res, 5.0) - com_x_at(res, 1.0) > 0.8      # forward (+x)
    # at the first of gait_node's 50 Hz ticks after the last command (4.95 s) + 0.5 s
    assert res.stats.watchdog_stops_s == [pytest.approx(5.46, abs=1e-6)]
    assert travel(res, 6.5, 7.9) < 0.005                      # stopped
    assert res.episode.series['omega'][-1] == 0.0
    assert res.metrics_over['omega_rad_s'] == pytest.approx(3.9)
    assert res.episode.metrics['head_yaw_rate_deg_s']['peak'] > 150.0   # uncorrected swing


@pytest.mark.sim
def test_joint_commands_bag_of_a_gait_run_moves_the_snake_like_the_gait_did(tmp_path):
    from snake_sim.evaluation.episode import run_episode
    entries = recorded_joint_commands(seconds=6.0)
    # Bad ones in between: skipped and counted, the run goes on.
    entries.append(('/snake/joint_commands', JS, 2.001,
                    joint_state(['joint_1_yaw'], [math.nan])))
    entries.append(('/snake/joint_commands', JS, 2.002,
                    joint_state(['joint_1_yaw', 'tail_fin'], [0.0, 0.0])))
    bag = write_bag(tmp_path / 'bag', entries, 'sqlite3')
    res = replay.run_replay(replay.read_bag(bag), GaitParams(), FLAT, tail_s=1.0)
    assert res.stats.skipped == {'non_finite': 1, 'unknown_names': 1}
    assert res.stats.used == 300
    live = run_episode(GaitParams(omega=3.9, alpha=ALPHA_41, **FAST), FLAT, 6.0,
                       command_rate_hz=50.0)
    moved_live = float(live.series['com_xy'][-1, 0] - live.series['com_xy'][0, 0])
    moved = com_x_at(res, 6.0) - com_x_at(res, 0.0)
    assert moved > 1.5
    assert moved == pytest.approx(moved_live, rel=0.05)
    assert travel(res, 6.2, 6.9) < 0.005                      # held after the last message
    m = res.episode.metrics
    assert m['head_yaw_rate_deg_s']['peak'] > 150.0
    assert m['body_lengths_per_cycle'] is None                # no gait: no cycles
    assert np.isnan(res.episode.series['omega']).all()


@pytest.mark.sim
def test_joy_bag_deadman_and_stick_forward_moves_it_release_stops_it(tmp_path):
    entries = []
    for k in range(140):                                      # 7 s at 20 Hz
        t = k * 0.05
        entries.append(('/joy', JOY, t, joy(stick_y=1.0, deadman=1.0 <= t < 5.0)))
    bag = write_bag(tmp_path / 'bag', entries, 'mcap')
    rec = replay.read_bag(bag)
    assert (rec.topic, rec.kind) == ('/joy', 'joy')
    res = replay.run_replay(rec, GaitParams(**FAST), FLAT,
                            teleop_params=replay.load_teleop_params('game_controller'),
                            tail_s=0.5)
    assert travel(res, 0.0, 1.0) < 0.02                       # stick without deadman
    assert com_x_at(res, 5.0) - com_x_at(res, 1.5) > 0.6      # 2.5 rad/s: about 0.27 m/s
    assert travel(res, 6.0, 7.4) < 0.005                      # released: stopped
    assert res.metrics_over['omega_rad_s'] == pytest.approx(2.5)
