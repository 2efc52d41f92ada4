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
Independent decoders of what a driver wrote to a pty, one per protocol, for the fault tests.

Each returns the frames that set pulses, as [(channel, pulse_us), ...] lists in the order
written, and raises AssertionError on a byte it cannot account for (so nothing on the wire
goes unchecked). A pulse of 0 (stop the pulses) is reported as 0.0.
"""

import re

from snake_driver.protocols import make_protocol


def check(protocol, data, cal, period_s):
    """
    Decode data and assert every pulse is inside its channel's calibrated min/max.

    Also asserts that no channel steps further between two frames than its servo's top
    speed allows in one frame period_s (plus two quantisation steps). Returns the frames.
    """
    frames = decode(protocol, data)
    limits = {j.channel: (j.min_us, j.max_us) for j in cal.joints}
    speed = {j.channel: j.max_speed_us_s for j in cal.joints}
    step_q = make_protocol(protocol).resolution_us
    last = {}
    outside = []
    too_fast = []
    for frame in frames:
        for ch, pulse in frame:
            if pulse == 0.0:       # stop the pulses (release): no pulse at all
                last.pop(ch, None)
                continue
            lo, hi = limits[ch]
            if not lo <= pulse <= hi:
                outside.append((ch, pulse))
            if ch in last and abs(pulse - last[ch]) > speed[ch] * period_s + 2 * step_q:
                too_fast.append((ch, last[ch], pulse))
            last[ch] = pulse
    assert not outside, f'{len(outside)} pulses outside the calibration: {outside[:5]}'
    assert not too_fast, f'{len(too_fast)} steps above the servo speed: {too_fast[:5]}'
    return frames


def decode(protocol, data):
    """Return the pulse-setting frames in data (bytes) for protocol (a snake_driver name)."""
    return {'ssc32': _ssc32, 'maestro': _maestro, 'lsc': _lsc, 'lx16a': _lx16a}[protocol](data)


_SSC_MOVE = re.compile(r'^((?:#\d+P\d+)+)(T\d+)?$')
_SSC_QUERY = re.compile(r'^(VER|Q|QP\d+(?: QP\d+)*)$')


def _ssc32(data):
    text = data.decode('ascii')
    assert text.endswith('\r') or not text, f'unterminated SSC-32 line at the end: {text[-40:]!r}'
    frames = []
    for line in text.split('\r')[:-1]:
        if _SSC_QUERY.match(line):
            continue
        m = _SSC_MOVE.match(line)
        assert m, f'SSC-32 line {line!r} is neither a move nor a query'
        frames.append([(int(c), float(p)) for c, p in re.findall(r'#(\d+)P(\d+)', m.group(1))])
    return frames


def _maestro(data):
    frames, i = [], 0
    while i < len(data):
        cmd = data[i]
        if cmd == 0x84:      # Set Target: channel, target lo7, hi7 (quarter-us)
            ch, lo, hi = data[i + 1:i + 4]
            frames.append([(ch, (lo | hi << 7) / 4.0)])
            i += 4
        elif cmd == 0x9F:    # Set Multiple Targets: count, first channel, pairs
            n, first = data[i + 1], data[i + 2]
            vals = data[i + 3:i + 3 + 2 * n]
            frames.append([(first + k, (vals[2 * k] | vals[2 * k + 1] << 7) / 4.0)
                           for k in range(n)])
            i += 3 + 2 * n
        elif cmd == 0x87:    # Set Speed
            i += 4
        elif cmd == 0x90:    # Get Position
            i += 2
        elif cmd in (0x93, 0xA1):    # Get Moving State, Get Errors
            i += 1
        else:
            raise AssertionError(f'Maestro byte {cmd:#04x} at {i} starts no command')
    return frames


def _lsc(data):
    frames, i = [], 0
    while i < len(data):
        assert data[i:i + 2] == b'\x55\x55', f'LSC frame at {i} does not start with 55 55'
        length, cmd = data[i + 2], data[i + 3]
        params = data[i + 4:i + 2 + length]
        if cmd == 3:
            n = params[0]
            frames.append([(params[3 + 3 * k], float(params[4 + 3 * k] | params[5 + 3 * k] << 8))
                           for k in range(n)])
        else:
            assert cmd == 15, f'LSC command {cmd} at {i} is not one the driver sends'
        i += 2 + length
    return frames


def _lx16a(data):
    frames, i = [], 0
    while i < len(data):
        assert data[i:i + 2] == b'\x55\x55', f'LX-16A frame at {i} does not start with 55 55'
        sid, length, cmd = data[i + 2], data[i + 3], data[i + 4]
        body = data[i + 2:i + 2 + length]
        assert (~sum(body)) & 0xFF == data[i + 2 + length], f'bad checksum at {i}'
        params = data[i + 5:i + 2 + length]
        if cmd == 1:
            pos = params[0] | params[1] << 8
            frames.append([(sid, 500.0 + 2.0 * pos)])
        elif cmd == 31:
            frames.append([(sid, 0.0)])
        else:
            assert cmd in (27, 28), f'LX-16A command {cmd} at {i} is not one the driver sends'
        i += 3 + length
    return frames
