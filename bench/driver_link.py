#!/usr/bin/env python3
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
Benchmark of the servo link: bytes per frame, highest frame rate, encode + write time.

For 16 servos (the seed robot), per protocol: the bytes of one frame, the highest frame rate
the line carries at 115200 baud (8N1, frames back to back), the frame rate the driver's link
actually achieves against an emulator on a pseudo-terminal (the link paces itself to the
baud rate; a pty has no baud rate of its own), and the time to encode and write one frame.
Run: .venv/bin/python bench/driver_link.py [--duration-s 2]
"""

import argparse
import math
import os
import statistics
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), 'test'))
sys.path.insert(0, os.path.dirname(HERE))

from emulators import make_emulator, PtyPort  # noqa: E402
import serial  # noqa: E402
from snake_driver.link import frame_budget, LinkConfig, ServoLink  # noqa: E402
from snake_driver.protocols import make_protocol, max_frame_rate_hz  # noqa: E402

BAUD = 115200
CHANNELS = {'ssc32': list(range(16)), 'maestro': list(range(16)),
            'lsc': list(range(1, 17)), 'lx16a': list(range(16))}


def frames_logged(protocol, emu, t0, t1):
    """Count the frames the emulator parsed between t0 and t1 (monotonic s)."""
    if protocol == 'ssc32':
        times = [e['t'] for e in emu.moves()]
    elif protocol == 'maestro':
        times = [e['t'] for e in emu.target_entries()]
    elif protocol == 'lsc':
        times = [e['t'] for e in emu.moves()]
    else:
        first = CHANNELS['lx16a'][0]
        times = [e['t'] for e in emu.moves() if e['id'] == first]
    return sum(1 for t in times if t0 <= t < t1)


def achieved_rate(protocol, seconds, readback, tmp):
    """Run a link flat out against an emulator; return (frames/s, LinkStatus)."""
    emu = make_emulator(protocol)
    path = os.path.join(tmp, f'bench_{protocol}')
    port = PtyPort(emu, path)
    chans = CHANNELS[protocol]
    cfg = LinkConfig(port=path, baud=BAUD, frame_rate_hz=1000.0, readback=readback,
                     query_rate_hz=10.0 if readback else 0.0, keepalive_s=0.0,
                     min_backoff_s=0.05)
    link = ServoLink(make_protocol(protocol), chans, [1500.0] * 16, [1e6] * 16, cfg)
    link.start()
    stop = threading.Event()

    def feed():
        k = 0
        while not stop.is_set():
            # A target that changes faster than frames go out: every frame carries news.
            link.submit([1500.0 + 400.0 * math.sin(0.01 * k + i) for i in range(16)])
            k += 1
            stop.wait(0.0005)
    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    t_start = time.monotonic() + 0.5
    time.sleep(0.5 + seconds)
    rate = frames_logged(protocol, emu, t_start, t_start + seconds) / seconds
    status = link.status()
    stop.set()
    feeder.join()
    link.stop()
    port.close()
    return rate, status


def encode_write_us(protocol, tmp, n=2000):
    """Return (encode us, write us) per frame: medians over n frames written to a pty."""
    emu = make_emulator(protocol)
    path = os.path.join(tmp, f'bench_w_{protocol}')
    port = PtyPort(emu, path)
    proto = make_protocol(protocol)
    chans = CHANNELS[protocol]
    ser = serial.Serial(path, BAUD, timeout=0, write_timeout=1.0)
    enc, wr = [], []
    for k in range(n):
        targets = [(c, 1500.0 + 300.0 * math.sin(0.01 * k + c)) for c in chans]
        t0 = time.perf_counter()
        data = proto.encode_move(targets, 20)
        t1 = time.perf_counter()
        ser.write(data)
        t2 = time.perf_counter()
        enc.append((t1 - t0) * 1e6)
        wr.append((t2 - t1) * 1e6)
        if k % 50 == 0:
            time.sleep(0.002)  # let the emulator drain the pty
    ser.close()
    port.close()
    return statistics.median(enc), statistics.median(wr)


def main():
    """Print the figures as a Markdown table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--duration-s', dest='seconds',
                    type=float, default=2.0, help='measuring time per run, s')
    args = ap.parse_args()
    print(f'16 servos, {BAUD} baud 8N1 ({BAUD // 10} bytes/s), frames back to back; '
          f'{args.seconds:g} s per run')
    print()
    print('| protocol | bytes/frame | line limit, frames/s | achieved, frames/s | '
          'achieved / limit | with read-back at 10 Hz, frames/s | encode, us | write, us |')
    print('|---|---|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory() as tmp:
        for protocol in ('ssc32', 'maestro', 'lsc', 'lx16a'):
            proto = make_protocol(protocol)
            period, move_ms, nbytes, _limit = frame_budget(proto, CHANNELS[protocol], 10000.0,
                                                           BAUD)
            limit = max_frame_rate_hz(nbytes, BAUD)
            rate, _s = achieved_rate(protocol, args.seconds, False, tmp)
            rate_rb, _s2 = achieved_rate(protocol, args.seconds, True, tmp)
            enc, wr = encode_write_us(protocol, tmp)
            print(f'| {protocol} | {nbytes} | {limit:.1f} | {rate:.1f} | {rate / limit:.3f} | '
                  f'{rate_rb:.1f} | {enc:.1f} | {wr:.1f} |')
    print()
    for protocol, baud in (('lsc', 9600), ('ssc32', 9600), ('ssc32', 38400)):
        proto = make_protocol(protocol)
        _p, _m, nbytes, limit = frame_budget(proto, CHANNELS[protocol], 50.0, baud)
        print(f'{protocol} at {baud} baud: {nbytes} bytes/frame, at most {limit:.1f} frames/s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
