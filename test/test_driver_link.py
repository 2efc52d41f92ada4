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
The serial link against emulators on a real pseudo-terminal: motion, faults, re-init.

"Unplug" closes the pty master and deletes the symlink that stands for the port, like a USB
adapter pulled out; "replug" makes a new pty at the same path and power-cycles the device.
"""

import threading
import time

from emulators import make_emulator, PtyPort, wait_for
import pytest
from snake_driver.link import LinkConfig, ServoLink
from snake_driver.protocols import make_protocol

CHANNELS = {'ssc32': list(range(16)), 'maestro': list(range(16)),
            'lsc': list(range(1, 17)), 'lx16a': list(range(16))}


class Mute:
    """A device that takes every byte and never answers (a controller without power)."""

    def feed(self, data, now):
        return b''

    def reset(self):
        pass


@pytest.fixture
def rig(tmp_path):
    """Build (emulator, PtyPort, ServoLink) rigs; everything is closed after the test."""
    made = []

    def build(protocol='ssc32', plug=True, speed=1e5, **cfg):
        emu = make_emulator(protocol)
        path = str(tmp_path / f'tty_{protocol}_{len(made)}')
        port = PtyPort(emu, path) if plug else None
        kw = {'port': path, 'baud': 115200, 'min_backoff_s': 0.02, 'max_backoff_s': 0.1,
              'reply_timeout_s': 0.05}
        kw.update(cfg)
        chans = CHANNELS[protocol]
        link = ServoLink(make_protocol(protocol), chans, [1500.0] * len(chans),
                         [speed] * len(chans), LinkConfig(**kw))
        made.append((port, link))
        link.start()
        return emu, port, link, path
    yield build
    for port, link in made:
        link.stop()
        if port is not None:
            port.close()


def at(emu, channels, pulses, protocol):
    p = make_protocol(protocol)
    return all(abs(emu.position_us(c) - p.quantize_us(u)) < 1e-6
               for c, u in zip(channels, pulses))


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lsc', 'lx16a'])
def test_link_drives_every_servo(rig, protocol):
    emu, _port, link, _path = rig(protocol)
    chans = CHANNELS[protocol]
    assert wait_for(lambda: link.status().link_up), link.status().last_error
    for k in range(2):
        want = [1300.0 + 25.0 * i + 200.0 * k for i in range(16)]
        link.submit(want)
        assert wait_for(lambda: at(emu, chans, want, protocol)), \
            [emu.position_us(c) for c in chans]
    s = link.status()
    assert s.frames_sent >= 2 and s.errors == 0 and s.link_up
    if protocol in ('ssc32', 'maestro', 'lx16a'):
        p = make_protocol(protocol)
        assert wait_for(lambda: link.status().readback_pulses[3] == pytest.approx(
            10.0 * (int(want[3]) // 10) if protocol == 'ssc32' else p.quantize_us(want[3])))
    # Every timed frame carries the frame period as its move time.
    if protocol == 'ssc32':
        timed = emu.moves()[1:]
        assert timed and all(m['time_ms'] == link.move_time_ms == 20 for m in timed)
        assert emu.moves()[0]['time_ms'] is None      # the first one is plain (the quirk)
        assert not any(m['jumped'] for m in timed)
    elif protocol == 'lsc':
        assert {m['time_ms'] for m in emu.moves()[1:]} == {20}
        assert s.battery_mv == 7400 or wait_for(lambda: link.status().battery_mv == 7400)
    elif protocol == 'lx16a':
        assert {m['time_ms'] for m in emu.moves()} == {20}
    else:
        assert emu.speed[0] == round(1e5 * 4 / 100)  # Set Speed from the speed limit
    assert not getattr(emu, 'errors', None)


def test_speed_limit_bounds_every_step(rig):
    # 1000 us/s at 50 frames/s: no frame may step more than 20 us.
    emu, _port, link, _path = rig('ssc32', speed=1000.0)
    assert wait_for(lambda: link.status().link_up)
    link.submit([1800.0] + [1500.0] * 15)
    assert wait_for(lambda: emu.position_us(0) == 1800.0, 2.0)
    path = [m['targets'][0] for m in emu.moves()]
    steps = [abs(b - a) for a, b in zip(path, path[1:])]
    assert path[0] == 1500 and path[-1] == 1800
    assert len(steps) >= 15 and max(steps) <= 21
    assert link.status().speed_limited_frames >= 14


def test_only_the_newest_target_is_sent(rig):
    emu, _port, link, _path = rig('ssc32')
    assert wait_for(lambda: link.status().link_up)
    for k in range(500):
        link.submit([1000.0 + k] + [1500.0] * 15)
    assert wait_for(lambda: emu.position_us(0) == 1499.0)
    # 500 submissions in a few ms, a handful of frames: nothing queued up behind the line.
    assert len(emu.moves()) < 20


def test_port_missing_at_start_is_retried(rig, tmp_path):
    emu, _port, link, path = rig('ssc32', plug=False)
    assert wait_for(lambda: 'cannot open' in link.status().last_error)
    assert not link.status().link_up
    kinds = [level for level, _m in link.drain_events()]
    assert kinds.count('warn') == 1          # said once, not once per retry
    port = PtyPort(emu, path)
    try:
        assert wait_for(lambda: link.status().link_up)
        link.submit([1600.0] * 16)
        assert wait_for(lambda: emu.position_us(15) == 1600.0)
    finally:
        link.stop()
        port.close()


def test_unplug_and_replug_reconnects_and_reinitialises(rig):
    emu, port, link, _path = rig('ssc32')
    assert wait_for(lambda: link.status().link_up)
    link.submit([1700.0] * 16)
    assert wait_for(lambda: emu.position_us(0) == 1700.0)
    port.unplug()
    assert wait_for(lambda: not link.status().link_up)
    assert 'link lost' in link.status().last_error or 'cannot open' in \
        link.status().last_error
    n_before = len(emu.moves())
    port.replug(reset=True)                  # the board comes back power-cycled
    assert wait_for(lambda: link.status().link_up)
    assert link.status().reconnects == 1
    assert wait_for(lambda: emu.position_us(0) == 1700.0)
    first = emu.moves()[n_before]
    assert first['time_ms'] is None and first['targets'][0] == 1700   # plain, at the hold
    link.submit([1650.0] * 16)
    assert wait_for(lambda: emu.position_us(0) == 1650.0)
    assert emu.moves()[-1]['time_ms'] == 20 and not emu.moves()[-1]['jumped']


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro'])
def test_controller_reset_is_detected_and_reinitialised(rig, protocol):
    emu, port, link, _path = rig(protocol, query_rate_hz=50.0)
    assert wait_for(lambda: link.status().link_up)
    link.submit([1600.0] * 16)
    assert wait_for(lambda: at(emu, CHANNELS[protocol], [1600.0] * 16, protocol))
    port.reset_device()                       # a brown-out: all pulses stop
    assert emu.position_us(0) == 0.0
    assert wait_for(lambda: link.status().resets_detected >= 1)
    assert wait_for(lambda: at(emu, CHANNELS[protocol], [1600.0] * 16, protocol))
    if protocol == 'ssc32':
        assert emu.moves()[-1]['time_ms'] is None   # plain positions first after a reset
    else:
        assert emu.speed[0] > 0                     # speed limits set again
    assert link.status().link_up


def test_a_controller_that_does_not_answer_is_reported_and_retried(rig):
    emu, port, link, _path = rig('ssc32')
    assert wait_for(lambda: link.status().link_up)
    port.device = Mute()                      # controller loses power, adapter stays
    assert wait_for(lambda: not link.status().link_up)
    assert 'not usable' in link.status().last_error or 'unanswered' in \
        link.status().last_error
    port.device = emu
    assert wait_for(lambda: link.status().link_up)
    assert link.status().reconnects >= 1 and link.status().missed_replies >= 3


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lx16a', 'lsc'])
def test_shutdown_eases_to_the_targets_then_releases(rig, protocol):
    # Replies get the time a real controller's would (the rig's 50 ms is for fault tests:
    # on a loaded machine the emulator's thread can miss it three times in a row).
    emu, port, link, _path = rig(protocol, speed=4000.0, reply_timeout_s=0.3)
    chans = CHANNELS[protocol]
    assert wait_for(lambda: link.status().link_up)
    link.submit([1800.0] * 16)
    assert wait_for(lambda: at(emu, chans, [1800.0] * 16, protocol))
    link.submit([1500.0] * 16, [2000.0] * 16)   # ease to neutral at 2000 us/s
    t0 = time.monotonic()
    # Patient: on a loaded machine 16 position reads one after the other can take seconds.
    ok = link.shutdown(release=True, timeout_s=10.0)
    st = link.status()
    assert ok, (f'{time.monotonic() - t0:.2f} s; up {st.link_up}, errors {st.errors}, missed '
                f'{st.missed_replies}, last error {st.last_error!r}; read {st.readback_pulses}; '
                f'sent {st.sent_pulses}; emulator {[emu.position_us(c) for c in chans]}; '
                f'events {link.drain_events()}; settle left {link._unsettled()}')
    # The emulator reads the bytes the driver wrote when its thread next runs; a release
    # that came before the move ended leaves the servo short of neutral for good.
    assert port.settle()
    if protocol == 'lsc':                       # no pulses-off command: left at neutral
        assert at(emu, chans, [1500.0] * 16, protocol)
    elif protocol == 'lx16a':
        assert at(emu, chans, [1500.0] * 16, protocol) and not any(emu.loaded.values())
    else:
        assert all(emu.position_us(c) == 0.0 for c in chans)
    if protocol == 'ssc32':
        last_moves = [m['targets'][0] for m in emu.moves()[-4:-1]]
        assert last_moves[-1] == 1500 and all(1500 <= p < 1800 for p in last_moves)


class _Lagging:
    """
    An emulator whose timed moves take lag_s longer than they were sent with.

    A servo under load, or a board behind a USB adapter's latency timer. It notes where the
    servos were when the release came.
    """

    def __init__(self, protocol, lag_s):
        self.emu = make_emulator(protocol)
        self.channels = CHANNELS[protocol]
        self.release = make_protocol(protocol).encode_release(self.channels)[:6]
        self.at_release = None
        servos = self.emu.servos
        for track in (servos.values() if isinstance(servos, dict) else servos):
            move = track.move
            track.move = lambda p, now, d, move=move: move(p, now, d + lag_s if d else d)

    def feed(self, data, now):
        if self.at_release is None and self.release in data:
            self.at_release = [self.emu.position_us(c, now) for c in self.channels]
        return self.emu.feed(data, now)

    def reset(self):
        self.emu.reset()

    def position_us(self, ch, now=None):
        return self.emu.position_us(ch, now)


@pytest.mark.parametrize('protocol', ['ssc32', 'maestro', 'lx16a'])
def test_shutdown_releases_only_once_the_controller_says_the_move_ended(tmp_path, protocol):
    # Moves take 0.4 s longer than the link asked: going by the move time alone releases
    # mid-move (the body drops where it is); asking the board (Q, Get Moving State) or the
    # bus servos (their position) releases at neutral.
    emu = _Lagging(protocol, 0.4)
    path = str(tmp_path / 'tty_lag')
    port = PtyPort(emu, path)
    chans = CHANNELS[protocol]
    link = ServoLink(make_protocol(protocol), chans, [1500.0] * 16, [1e5] * 16,
                     LinkConfig(port=path, reply_timeout_s=0.3, min_backoff_s=0.02,
                                max_backoff_s=0.1))
    try:
        link.start()
        assert wait_for(lambda: link.status().link_up)
        link.submit([1700.0] * 16)
        assert wait_for(lambda: at(emu, chans, [1700.0] * 16, protocol))
        link.submit([1500.0] * 16)
        assert link.shutdown(release=True, timeout_s=5.0)
        assert port.settle()
        assert emu.at_release == [make_protocol(protocol).quantize_us(1500.0)] * 16
    finally:
        link.stop()
        port.close()


class _LossyBus:
    """A bus on which every n-th position reply is lost (noise, or a reply that came late)."""

    def __init__(self, inner, n):
        self.inner, self.n, self.replies, self.lost = inner, n, 0, 0
        self.asked = {}              # servo ID: position reads it was sent

    def feed(self, data, now):
        reply = self.inner.feed(data, now)
        for i in range(len(data) - 4):
            if data[i:i + 2] == b'\x55\x55' and data[i + 3] == 3 and data[i + 4] == 28:
                self.asked[data[i + 2]] = self.asked.get(data[i + 2], 0) + 1
        if len(reply) == 8 and reply[4] == 28:
            self.replies += 1
            if self.replies % self.n == 0:
                self.lost += 1
                return b''
        return reply

    def reset(self):
        self.inner.reset()


def test_a_lost_reply_delays_the_ease_but_never_starves_the_last_servos(tmp_path):
    # One position reply in five is lost. The link used to start every settle round again at
    # the first servo after a miss: on a loaded machine (replies late) the servos at the end
    # of the bus were never read after the last move, and shutdown gave up with the link up
    # ("no reply to SERVO_POS_READ"). A round now asks only the servos not yet seen to arrive.
    lagging = _Lagging('lx16a', 0.4)
    bus = _LossyBus(lagging, 5)
    port = PtyPort(bus, str(tmp_path / 'tty_lossy'))
    chans = CHANNELS['lx16a']
    link = ServoLink(make_protocol('lx16a'), chans, [1500.0] * 16, [1e5] * 16,
                     # Patient, as the test above, and more misses in a row allowed: this test
                     # is about starvation, and on a loaded machine (the emulator is a thread
                     # of this process) late replies add to the lost ones.
                     LinkConfig(port=port.path, reply_timeout_s=0.3, min_backoff_s=0.02,
                                max_backoff_s=0.1, max_missed_replies=10))
    try:
        link.start()
        assert wait_for(lambda: link.status().link_up)
        link.submit([1700.0] * 16)
        assert wait_for(lambda: at(lagging, chans, [1700.0] * 16, 'lx16a'))
        link.submit([1500.0] * 16)
        bus.asked.clear()
        assert link.shutdown(release=True, timeout_s=10.0), link.status()
        assert port.settle()
        assert bus.lost >= 2                           # the bus did lose replies meanwhile
        assert sorted(bus.asked) == chans               # every servo was read after the move
        assert lagging.at_release == [1500.0] * 16      # and released where it arrived
    finally:
        link.stop()
        port.close()


def test_a_lost_reply_does_not_stop_the_read_back_round(rig):
    # With read-back on, the round of 16 position reads goes on past a lost reply: every
    # servo keeps being read (joint_states' positions), not only the first few.
    emu, port, link, _path = rig('lx16a', readback=True, query_rate_hz=20.0,
                                 reply_timeout_s=0.3, max_missed_replies=10)
    assert wait_for(lambda: link.status().link_up)
    port.device = bus = _LossyBus(emu, 5)   # 5: not a divisor of the round (16 reads)
    link.submit([1600.0] * 16)
    assert wait_for(lambda: bus.lost >= 4 and len(bus.asked) == 16
                    and min(bus.asked.values()) >= 2, 15.0), (bus.lost, bus.asked)
    assert wait_for(lambda: all(r == 1600.0 for r in link.status().readback_pulses), 10.0), \
        link.status().readback_pulses
    assert link.status().link_up


def test_submit_is_safe_from_other_threads(rig):
    # Two threads hammering submit() hold the GIL: replies get a real controller's time.
    emu, _port, link, _path = rig('maestro', reply_timeout_s=0.3)
    assert wait_for(lambda: link.status().link_up)
    stop = threading.Event()

    def hammer(offset):
        k = 0
        while not stop.is_set():
            link.submit([1500.0 + offset + (k % 7)] * 16)
            k += 1
    threads = [threading.Thread(target=hammer, args=(o,)) for o in (0.0, 100.0)]
    for t in threads:
        t.start()
    time.sleep(0.2)
    stop.set()
    for t in threads:
        t.join()
    final = link.targets()
    assert wait_for(lambda: at(emu, CHANNELS['maestro'], final, 'maestro'))
    assert link.status().errors == 0
