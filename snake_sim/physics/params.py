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
Simulation parameters: one flat frozen dataclass, validated on construction.

The field names are also the sim_node's parameter names and the keys of config/sim.yaml,
so one name means one thing everywhere (docs/simulation.md lists them with their units).
SimNodeSettings holds sim_node's own settings. Each field is declared once, in its field
metadata (snake_common.fields): validation, descriptors and the docs table come from it.
"""

import dataclasses
import math
import typing

from snake_common.body import body_field
from snake_common.fields import dep, field, ref, validate
from snake_common.validation import one_of
from snake_sim.physics.servo_model import PROFILES as SERVO_PROFILES

GROUND_MODELS = ('wheels', 'isotropic')
# Head IMU orientation: the simulator's exact one, one integrated from the measured gyro
# (it drifts with the bias), or none (a bare 6-axis part: zero quaternion, covariance -1).
IMU_ORIENTATIONS = ('exact', 'integrated', 'absent')
SCENE_OBJECTS = ('cubes', 'cans', 'step', 'seek')
GRAVITY_M_S2 = 9.81


# The command paths of a simulation (snake_sim.physics.actuation): the ideal one, or a
# board's, through the driver's own chain and link.
ACTUATIONS = ('ideal', 'ssc32', 'maestro', 'lsc', 'lx16a')


@dataclasses.dataclass(frozen=True)
class SimParams:
    """
    Model, ground, servos, physics, scene and camera of the simulated snake.

    Model: n_segments, spacing_m (joint spacing), segment_length_m / _width_m / _height_m
    (the box of each segment), segment_mass_kg, joint_limit_rad (+-, both axes).
    Physics: physics_rate_hz (fixed step), solver_iterations.
    Ground: ground ('wheels': a passive wheel per segment as a force model in the segment's
    own frame; 'isotropic': plain contact friction, no wheels); wheel_lateral_damping_n_s_m
    and wheel_lateral_mu (sideways: viscous, capped at mu x load), wheel_rolling_mu and
    wheel_rolling_v0_m_s (rolling drag along the segment, smoothed below v0);
    ground_friction (contact friction of the isotropic ground).
    Servos: servo_max_speed_rad_s, servo_max_torque_n_m, servo_kp_per_s (speed demand per
    rad of error), servo_velocity_feedforward (add the command's velocity to the demand).
    Scene: objects, any of 'cubes' (six cubes in a row ahead), 'cans' (two cans 0.5 m apart
    ahead), 'step' (a low step ahead), 'seek' (the seek task's red can 2.5 m away, 20 deg
    left, and distractors: snake_sim.physics.scene.SEEK_SCENE).
    Servo deadband: servo_deadband_rad (a servo ignores a target change smaller than this).
    servo_profile: 'ideal' (the servo above: PyBullet's position motor) or a hobby servo
    class of snake_sim.physics.servo_model (deadband, resolution, backlash, loop lag and
    torque-speed line from its datasheet; it then replaces servo_max_speed_rad_s,
    servo_max_torque_n_m, servo_kp_per_s and servo_deadband_rad).
    Head IMU (snake_sim.physics.sensors): imu_rate_hz, imu_latency_s (sample to delivery),
    imu_bandwidth_hz (the gyro's digital low-pass filter, 0 = none),
    gyro_noise_rad_s (white noise std per sample), gyro_bias_rad_s (constant, every axis),
    gyro_bias_walk_rad_s_per_sqrt_s (bias random walk), imu_orientation ('exact',
    'integrated', 'absent'), sensor_seed. The defaults are the ideal sensor: exact,
    undelayed, noise-free. profile(name) loads a named set (config/profiles/<name>.yaml).
    Start: start_x_m, start_y_m, start_heading_rad (the head's yaw in the world).
    Camera: camera_width_px, camera_height_px, camera_hfov_rad, camera_rate_hz,
    camera_near_m, camera_far_m.
    """

    # The body (snake_common.body: one statement for the URDF, the sim and the nodes).
    n_segments: int = body_field('n_segments')
    spacing_m: float = body_field('spacing_m')
    segment_length_m: float = body_field('segment_length_m')
    segment_width_m: float = body_field('segment_width_m')
    segment_height_m: float = body_field('segment_height_m')
    segment_mass_kg: float = body_field('segment_mass_kg')
    joint_limit_rad: float = body_field('joint_limit_rad')
    physics_rate_hz: float = field(240.0, 'fixed physics step rate', 'Hz', 30.0, 10000.0,
                                   read_only=True)
    solver_iterations: int = field(10, 'PyBullet constraint solver iterations per step', '',
                                   1, 1000, read_only=True)
    ground: str = field('wheels', 'ground model', choices=GROUND_MODELS, read_only=True)
    wheel_lateral_damping_n_s_m: float = field(
        30.0, 'wheels: sideways damping per wheel (the top keeps the explicit force stable '
        'at this step and mass)', 'N s/m', 0.0,
        dep('segment_mass_kg * physics_rate_hz', 1e6), read_only=True)
    wheel_lateral_mu: float = field(1.0, 'wheels: sideways force cap, times the wheel load', '',
                                    0.0, 10.0, read_only=True)
    wheel_rolling_mu: float = field(0.05, 'wheels: rolling drag, times the wheel load', '', 0.0,
                                    1.0, read_only=True)
    wheel_rolling_v0_m_s: float = field(0.01, 'wheels: rolling drag smoothing speed', 'm/s',
                                        1e-4, 1.0, read_only=True)
    ground_friction: float = field(0.5, 'isotropic ground: contact friction coefficient', '',
                                   0.0, 10.0, read_only=True)
    servo_max_speed_rad_s: float = body_field('servo_max_speed_rad_s')
    servo_max_torque_n_m: float = body_field('servo_max_torque_n_m')
    servo_kp_per_s: float = field(48.0, 'servo position gain: speed demand per rad of error',
                                  '1/s', 0.0, ref('physics_rate_hz', 10000.0), low_open=True,
                                  read_only=True)
    servo_velocity_feedforward: bool = field(False, 'servo adds the command velocity to its '
                                             'speed demand', read_only=True)
    servo_deadband_rad: float = field(0.0, 'servo deadband: a target change smaller than this '
                                      'is ignored', 'rad', 0.0, 0.5, read_only=True)
    servo_profile: str = field('ideal', 'servo model: ideal (a position motor) or a hobby '
                               'servo class with its datasheet figures (docs/hardware.md)',
                               choices=('ideal',) + tuple(SERVO_PROFILES), read_only=True)
    imu_rate_hz: float = field(100.0, 'head/imu sample rate (sim time)', 'Hz', 1.0,
                               ref('physics_rate_hz', 10000.0), read_only=True)
    imu_latency_s: float = field(0.0, 'head/imu delay from sample to publication (sim time)',
                                 's', 0.0, 1.0, read_only=True)
    imu_bandwidth_hz: float = field(0.0, "the gyro's low-pass filter (a MEMS part's DLPF): "
                                    'second-order Butterworth at the physics rate',
                                    'Hz', 0.0, dep('physics_rate_hz / 2', 5000.0),
                                    high_open=True, note='0.0 = none (the exact rate)',
                                    read_only=True)
    gyro_noise_rad_s: float = field(0.0, 'gyro white noise, std per sample', 'rad/s', 0.0, 10.0,
                                    read_only=True)
    gyro_bias_rad_s: float = field(0.0, 'gyro constant bias, every axis', 'rad/s', -10.0, 10.0,
                                   read_only=True)
    gyro_bias_walk_rad_s_per_sqrt_s: float = field(0.0, 'gyro bias random walk',
                                                   'rad/s per sqrt(s)', 0.0, 10.0,
                                                   read_only=True)
    imu_orientation: str = field('exact', 'head/imu orientation (absent: zero quaternion, '
                                 'orientation_covariance[0] = -1)', choices=IMU_ORIENTATIONS,
                                 read_only=True)
    sensor_seed: int = field(0, 'seed of the sensor noise', '', 0, 2 ** 31 - 1, read_only=True)
    objects: tuple = field((), 'scene objects (sim_node: the scene parameter)', check=False,
                           choices=SCENE_OBJECTS, read_only=True)
    start_x_m: float = field(0.0, 'start position x', 'm', -1000.0, 1000.0, read_only=True)
    start_y_m: float = field(0.0, 'start position y', 'm', -1000.0, 1000.0, read_only=True)
    start_heading_rad: float = field(0.0, 'start heading (yaw of the head)', 'rad',
                                     -4.0 * math.pi, 4.0 * math.pi, read_only=True)
    camera_width_px: int = field(160, 'head camera image width', 'px', 16, 4096, read_only=True)
    camera_height_px: int = field(120, 'head camera image height', 'px', 16, 4096,
                                  read_only=True)
    camera_hfov_rad: float = field(math.radians(57.8), 'head camera horizontal field of view '
                                   '(5 to 170 deg)', 'rad', math.radians(5.0),
                                   math.radians(170.0), read_only=True)
    camera_rate_hz: float = field(30.0, 'head camera frame rate', 'Hz', 0.1,
                                  ref('physics_rate_hz', 10000.0), read_only=True)
    camera_near_m: float = field(0.02, 'head camera near clipping plane', 'm', 1e-4, 10.0,
                                 read_only=True)
    camera_far_m: float = field(30.0, 'head camera far clipping plane', 'm',
                                ref('camera_near_m', 1e-4), 1e4, low_open=True, read_only=True)

    def __post_init__(self) -> None:
        validate(self)   # every field's type and range, from its metadata (snake_common.fields)
        objects = self.objects
        if isinstance(objects, str):
            objects = tuple(o for o in objects.replace('+', ',').split(',') if o.strip())
        objects = tuple(o.strip() for o in objects)
        for o in objects:
            one_of('objects', o, SCENE_OBJECTS + ('flat',))
        object.__setattr__(self, 'objects', tuple(o for o in objects if o != 'flat'))

    @property
    def dt_s(self) -> float:
        """Return the fixed physics step, s."""
        return 1.0 / self.physics_rate_hz

    @property
    def body_length_m(self) -> float:
        """Return the length of the straight snake as n joint spacings, m (0.99 m by default)."""
        return self.n_segments * self.spacing_m

    @property
    def max_stable_damping_n_s_m(self) -> float:
        """Return the largest wheel_lateral_damping_n_s_m an explicit step keeps stable: m / dt."""
        return self.segment_mass_kg * self.physics_rate_hz

    @classmethod
    def profile(cls, name: str, **changes: typing.Any) -> 'SimParams':
        """
        Return the SimParams of a named profile, config/profiles/<name>.yaml, with changes.

        The file is a ROS parameter file (its sim_node section holds SimParams fields), so
        the same file configures sim_node (--params-file) and an in-process episode.
        'ideal' is the defaults. Raises FileNotFoundError for an unknown name and
        ValueError for a key that is not a SimParams field.
        """
        values: dict[str, typing.Any] = {} if name == 'ideal' else profile_values(name)
        values.update(changes)
        return cls(**values)

    def replace(self, **changes: typing.Any) -> 'SimParams':
        """Return a validated copy with changes applied."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, typing.Any]:
        """Return the fields as a plain dict (for reports and YAML)."""
        out = dataclasses.asdict(self)
        out['objects'] = list(self.objects)
        return out


# sim_node's own settings: here, beside SimParams, so that the field metadata of every sim_node
# parameter is in one file without rclpy (snake_common.fields; tools/param_tables.py).
@dataclasses.dataclass(frozen=True)
class SimNodeSettings:
    """sim_node's settings that are not SimParams fields: scene, time, outputs, report."""

    scene: str = field('cubes', 'scene objects, comma separated: flat (none) or any of '
                       + ', '.join(SCENE_OBJECTS), read_only=True)
    gui: bool = field(False, 'open the PyBullet GUI window (needs a display)', read_only=True)
    real_time: bool = field(True, 'true: follow the wall clock; false: run as fast as possible')
    publish_clock: bool = field(False, 'publish /clock with the simulation time (the sim owns '
                                'time); message stamps are then simulation time')
    camera_enabled: bool = field(True, 'render and publish the head camera')
    command_timeout_s: float = field(0.5, 'no joint_commands for this long (node clock): hold '
                                     'the pose', 's', 0.0, 3600.0,
                                     note='0.0 disables, else at least 0.01 s',
                                     min_on=0.01)
    command_extrapolation_s: float = field(
        0.05, 'between commands, targets follow the command velocity for up to this long (a '
        'servo move time)', 's', 0.0, 1.0, note='0.0 = hold each command')
    actuation: str = field('ideal', 'command path to the servos: ideal (each command followed '
                           'at every physics step, only the simulation has it) or a board '
                           "(the driver's actuation chain and link, frames at the board's "
                           'cadence, the board model)', choices=ACTUATIONS, read_only=True)
    actuation_baud: int = field(0, 'line speed of the simulated board', 'bit/s', 0, 10_000_000,
                                note="0 = the protocol's default", read_only=True)
    actuation_phase_s: float = field(0.0, 'when the simulated link connects: the phase of its '
                                     "frames against the gait's ticks", 's', 0.0, 1.0,
                                     read_only=True)
    actuation_servo_class: str = field(
        'none', "the servo class the simulated board's driver chain compensates, as "
        "driver_node's servo_class (its backlash inverse)",
        choices=('none',) + tuple(SERVO_PROFILES), read_only=True,
        note='none = no compensation')
    state_rate_hz: float = field(50.0, 'joint_states, odom, body/odom and TF rate (sim time)',
                                 'Hz', 0.1, 1000.0)
    lockstep: bool = field(False, 'sim-owned time in lockstep with the gait: advance one '
                           'lockstep_period_s only once a joint_commands stamped in the current '
                           'period has come (needs publish_clock; gait_node with use_sim_time)',
                           read_only=True)
    lockstep_period_s: float = field(0.02, 'lockstep: sim time advanced per joint_commands '
                                     '(gait_node rate_hz 50 = 0.02)', 's', 0.001, 1.0,
                                     read_only=True)
    lockstep_clock_gap_s: float = field(0.01, 'lockstep: wall time between the last message of '
                                        'a period and its /clock (lets the IMU samples reach '
                                        'the gait first)', 's', 0.0001, 1.0, read_only=True)
    report_path: str = field('', 'write report.json (snake-sim metrics from the ground truth) '
                             'here on shutdown', note="'' = off", read_only=True)
    report_warmup_s: float = field(20.0, 'report: sim time skipped before recording', 's', 0.0,
                                   1e5, read_only=True)
    run_duration_s: float = field(0.0, 'stop the simulation at this sim time and write the '
                                  'report', 's', 0.0, 1e6, note='0.0 = run until shut down',
                                  read_only=True)
    diagnostics_rate_hz: float = field(1.0, 'diagnostics rate (wall time)', 'Hz', 0.01, 100.0)
    serial_port: str = field('', 'stand behind a serial line: make a pty with a symlink here '
                             'for the real driver_node, move the servos from its bytes through '
                             'the board model (joint_commands then ignored; needs real_time, '
                             'no lockstep)', note="'' = off", read_only=True)
    serial_protocol: str = field('ssc32', 'serial_port: the board the driver talks to',
                                 choices=('ssc32', 'maestro', 'lsc', 'lx16a'), read_only=True)
    serial_baud: int = field(0, 'serial_port: the line speed the board models (driver_node '
                             'baud)', 'bit/s', 0, 10_000_000, note='0 = the protocol default',
                             read_only=True)
    serial_calibration_file: str = field('', 'serial_port: the calibration the driver uses '
                                         '(pulse -> angle)', note="'' = the driver's default "
                                         'for the protocol', read_only=True)

    def __post_init__(self) -> None:
        validate(self)


def profile_path(name: str) -> str:
    """Return the path of config/profiles/<name>.yaml (FileNotFoundError if missing)."""
    from snake_common.resources import config_path
    return config_path(f'profiles/{name}.yaml')


def profile_values(name: str) -> dict[str, typing.Any]:
    """Return the SimParams fields set by profile name (its sim_node section), a dict."""
    import yaml
    with open(profile_path(name)) as f:
        doc = yaml.safe_load(f) or {}
    values: dict[str, typing.Any] = {}
    for key, section in doc.items():
        if key.split('/')[-1] == 'sim_node':
            values.update(section.get('ros__parameters', {}))
    fields = {f.name for f in dataclasses.fields(SimParams)}
    unknown = sorted(set(values) - fields)
    if unknown:
        raise ValueError(f'profile {name!r}: {unknown} are not SimParams fields')
    return values
