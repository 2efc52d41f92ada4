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
snake-servo: calibrate and try servos without ROS.

  snake-servo list-ports
  snake-servo [options] centre [options]       every joint to neutral
  snake-servo [options] move JOINT DEGREES     one joint to an angle (others untouched)
  snake-servo [options] sweep JOINT [--amplitude-deg A] [--period-s T] [--cycles N]
  snake-servo [options] pulse CHANNEL US       a raw pulse width on one channel
  snake-servo [options] release CHANNEL...     stop the pulses (servos go limp)

Options: --port, --baud, --protocol, --calibration, --n-segments, --speed-deg-s. It uses the
same protocol encoders and serial link as driver_node (speed limit, pacing, SSC-32 plain
first position). move, sweep and pulse drive only the one channel they name.
"""

import argparse
import math
import os
import sys
import time

from snake_common.cli_support import ArgumentParser, finite, from_field, number, positive, run_main
from snake_common.joints import joint_names
from snake_driver.calibration import check_fits_protocol, default_calibration_path
from snake_driver.calibration import load_calibration
from snake_driver.link import LinkConfig, ServoLink
from snake_driver.node_settings import DriverSettings
from snake_driver.protocols import make_protocol


def _link_options(ap, defaults=True):
    """
    Add the link options to ap; with defaults=False they are left unset unless given.

    The subcommands take them too (`snake-servo centre --port X`): there no default may
    override what was given before the subcommand. port, baud, protocol and n_segments are
    driver_node's settings: their defaults, ranges and choices.
    """
    def d(value):
        return value if defaults else argparse.SUPPRESS

    def setting(name):
        kw = from_field(DriverSettings, name)
        kw['default'] = d(kw.get('default'))
        return kw
    drv = DriverSettings()
    ap.add_argument('--port', **setting('port'), help=f'serial device (default {drv.port})')
    ap.add_argument('--baud', **setting('baud'), help=f'bit/s (default {drv.baud})')
    ap.add_argument('--protocol', **setting('protocol'),
                    help=f'controller protocol (default {drv.protocol})')
    ap.add_argument('--calibration', default=d(''),
                    help='calibration YAML (default: the packaged seed_robot.yaml)')
    ap.add_argument('--n-segments', **setting('n_segments'),
                    help=f'snake segments (default {drv.n_segments})')
    ap.add_argument('--speed-deg-s', type=positive(float, 3600.0, 'deg/s'), default=d(60.0),
                    help='joint speed for moves, deg/s (default 60)')
    ap.add_argument('--timeout-s', type=positive(float, 3600.0, 's'), default=d(5.0),
                    help='longest wait for the link and for a move, s (default 5)')


def _parser():
    ap = ArgumentParser(prog='snake-servo', description=__doc__.split('\n\n')[0],
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        epilog='See docs/driver.md, "Calibrating your robot". The options '
                        'may come before or after the subcommand.')
    _link_options(ap)
    after = ArgumentParser(add_help=False)
    _link_options(after.add_argument_group('link options (also before the subcommand)'),
                  defaults=False)
    sub = ap.add_subparsers(dest='command', required=True)
    sub.add_parser('list-ports', help='list serial ports')
    sub.add_parser('centre', aliases=['center'], help='every joint to neutral', parents=[after])
    mv = sub.add_parser('move', help='one joint to an angle', parents=[after])
    mv.add_argument('joint', help='joint name, e.g. joint_1_yaw')
    mv.add_argument('degrees', type=finite, help='joint angle, deg')
    sw = sub.add_parser('sweep', help='sweep one joint back and forth', parents=[after])
    sw.add_argument('joint')
    sw.add_argument('--amplitude-deg', type=number(0.0, 180.0, 'deg', low_open=True),
                    default=30.0, help='clamped to the calibrated range of the joint (default 30)')
    sw.add_argument('--period-s', type=positive(float, 3600.0, 's'), default=4.0)
    sw.add_argument('--cycles', type=positive(float, 1000.0), default=2.0)
    pu = sub.add_parser('pulse', help='a raw pulse width on one channel (find neutral/limits)',
                        parents=[after])
    pu.add_argument('channel', type=int)
    pu.add_argument('pulse_us', type=finite,
                    help='us; clamped to the calibrated min_us .. max_us of the channel')
    rl = sub.add_parser('release', help='stop the pulses on channels', parents=[after])
    rl.add_argument('channels', type=int, nargs='+')
    return ap


def list_ports(out=None):
    """Print the serial ports pyserial finds (and /dev/serial/by-id links); return the count."""
    from serial.tools import list_ports as lp
    out = sys.stdout if out is None else out
    ports = sorted(lp.comports(), key=lambda p: p.device)
    for p in ports:
        print(f'{p.device}\t{p.description}\t{p.hwid}', file=out)
    if not ports:
        print('no serial ports found', file=out)
    by_id = '/dev/serial/by-id'
    if os.path.isdir(by_id):
        for name in sorted(os.listdir(by_id)):
            link = os.path.join(by_id, name)
            print(f'{link} -> {os.path.realpath(link)}', file=out)
    return len(ports)


class _Session:
    """A link to some channels, brought up with bounded waits."""

    def __init__(self, args, protocol, channels, hold_us, speed_us_s, limits):
        cfg = LinkConfig(port=args.port, baud=args.baud, readback=False, query_rate_hz=2.0,
                         min_backoff_s=0.2, max_backoff_s=1.0)
        self.timeout_s = args.timeout_s
        self.link = ServoLink(protocol, channels, hold_us, speed_us_s, cfg,
                              pulse_limits_us=limits)
        self.link.start()

    def up(self):
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            if self.link.status().link_up:
                return True
            time.sleep(0.02)
        return False

    def wait_reached(self):
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            if self.link.reached():
                time.sleep(self.link.move_time_ms / 1000.0 + 0.02)
                return True
            time.sleep(0.01)
        return False

    def close(self):
        self.link.stop()


def main(argv=None):
    """Run snake-servo; return 0 done, 2 for a bad argument, 1 if the file or the link fails."""
    return run_main('snake-servo', _main, argv)


def _warn(text):
    print(f'snake-servo: warning: {text}', file=sys.stderr)


def _main(argv):
    ap = _parser()
    args = ap.parse_args(argv)
    if args.command == 'list-ports':
        list_ports()
        return 0
    protocol = make_protocol(args.protocol)
    lo_ch, hi_ch = protocol.channel_range
    wanted = [args.channel] if args.command == 'pulse' else \
        args.channels if args.command == 'release' else []
    for ch in wanted:
        if not lo_ch <= ch <= hi_ch:
            ap.error(f'channel {ch} is not on a {args.protocol} board: channels are '
                     f'{lo_ch} .. {hi_ch}')
    names = joint_names(args.n_segments)
    path = args.calibration or default_calibration_path()
    # A calibration that cannot be used is a failure of the file (exit 1, one line).
    cal = load_calibration(path, names)
    check_fits_protocol(cal, protocol.channel_range, protocol.pulse_range_us, args.protocol)
    speed_rad_s = math.radians(args.speed_deg_s)
    index = cal.index()
    joint = None
    if args.command in ('move', 'sweep'):
        if args.joint not in index:
            ap.error(f'joint {args.joint!r} is not one of {names[0]} .. {names[-1]}')
        joint = cal.joints[index[args.joint]]
    by_channel = {j.channel: j for j in cal.joints}
    if args.command == 'pulse' and args.channel not in by_channel:
        ap.error(f'channel {args.channel} has no joint in {path} (channels '
                 f'{min(by_channel)} .. {max(by_channel)}): add it to the calibration first, '
                 'so that its pulse limits are known')

    if args.command in ('centre', 'center'):
        session = _Session(args, protocol, cal.channels, cal.neutral_pulses(),
                           [speed_rad_s * j.us_per_rad for j in cal.joints],
                           cal.pulse_limits_us())
        targets = cal.neutral_pulses()
        what = 'all joints at neutral'
    elif args.command in ('move', 'sweep'):
        assert joint is not None       # found above, or ap.error exited
        lo, hi = (math.degrees(a) for a in joint.angle_limits_rad())
        if args.command == 'move' and not lo <= args.degrees <= hi:
            _warn(f'{joint.name} {args.degrees:g} deg is outside its calibrated range '
                  f'{lo:.1f} .. {hi:.1f} deg: clamped')
        if args.command == 'sweep' and args.amplitude_deg > min(-lo, hi):
            _warn(f'--amplitude-deg {args.amplitude_deg:g} is more than the calibrated range '
                  f'of {joint.name}, {lo:.1f} .. {hi:.1f} deg: sweeping +-'
                  f'{min(-lo, hi):.1f} deg')
            args.amplitude_deg = min(-lo, hi)
        session = _Session(args, protocol, [joint.channel], [joint.neutral_us],
                           [speed_rad_s * joint.us_per_rad], [(joint.min_us, joint.max_us)])
        targets = [joint.pulse_us(math.radians(getattr(args, 'degrees', 0.0)))]
        what = f'{joint.name} (channel {joint.channel}) at {targets[0]:.0f} us'
    elif args.command == 'pulse':
        j = by_channel[args.channel]
        pulse = min(max(args.pulse_us, j.min_us), j.max_us)
        if pulse != args.pulse_us:
            _warn(f'pulse {args.pulse_us:g} us is outside the calibrated range of channel '
                  f'{args.channel}, {j.min_us:g} .. {j.max_us:g} us ({j.name}): clamped to '
                  f'{pulse:g} us')
        session = _Session(args, protocol, [args.channel], [pulse], [1e6],
                           [(j.min_us, j.max_us)])
        targets = [pulse]
        what = f'channel {args.channel} at {pulse:g} us'
    else:
        return _release(args, protocol)
    try:
        if not session.up():
            print(f'snake-servo: error: no link to a {args.protocol} controller on '
                  f'{args.port}: {session.link.status().last_error}', file=sys.stderr)
            return 1
        session.link.submit(targets)
        if not session.wait_reached():
            print('snake-servo: error: the move did not finish in time', file=sys.stderr)
            return 1
        if args.command == 'sweep' and joint is not None:
            _sweep(session, joint, args)
            what = f'swept {joint.name} +-{args.amplitude_deg:g} deg, back at neutral'
        print(what)
        return 0
    finally:
        session.close()


def _release(args, protocol):
    """Write the protocol's pulses-off bytes straight to the port (nothing is moved first)."""
    import serial
    if not protocol.has_release:
        print(f'snake-servo: error: {args.protocol} cannot stop the pulses', file=sys.stderr)
        return 2
    try:
        with serial.Serial(args.port, args.baud, timeout=0, write_timeout=1.0) as ser:
            ser.write(protocol.encode_release(args.channels))
            ser.flush()
    except OSError as e:
        print(f'snake-servo: error: cannot write to {args.port}: {e}', file=sys.stderr)
        return 1
    print('released channels ' + ', '.join(str(c) for c in args.channels))
    return 0


def _sweep(session, joint, args):
    """Run a sine sweep of one joint at 50 Hz, then return it to neutral."""
    t0 = time.monotonic()
    dur = args.cycles * args.period_s
    while True:
        t = time.monotonic() - t0
        if t >= dur:
            break
        a = math.radians(args.amplitude_deg) * math.sin(2.0 * math.pi * t / args.period_s)
        session.link.submit([joint.pulse_us(a)])
        time.sleep(0.02)
    session.link.submit([joint.neutral_us])
    session.wait_reached()


if __name__ == '__main__':
    sys.exit(main())
