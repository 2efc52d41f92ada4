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
The old names of a package never released, and the one thing they are for: an error.

One table: ROS parameters and dataclass fields, command-line flags (with their leading --),
calibration keys. An old name given anywhere is refused with a message that names the new
one (renamed_message); nothing maps or converts it. Pure, no imports.
"""

RENAMED = {
    # gait_node (GaitParams, GaitNodeSettings)
    'g': 'correction_gain', 'h': 'correction_phase',
    'max_joint_speed_rad_s': 'servo_max_speed_rad_s',
    'command_timeout': 'command_timeout_s', 'imu_timeout': 'imu_timeout_s',
    # teleop_node (TeleopParams)
    'scale_omega': 'scale_omega_rad_s', 'scale_omega_turbo': 'scale_omega_turbo_rad_s',
    'scale_gamma': 'scale_gamma_rad', 'alpha_initial': 'alpha_initial_rad',
    'alpha_step': 'alpha_step_rad', 'alpha_min': 'alpha_min_rad', 'alpha_max': 'alpha_max_rad',
    # driver_node (DriverSettings); sim_node's command_timeout is above
    'shutdown_timeout': 'shutdown_timeout_s', 'reply_timeout': 'reply_timeout_s',
    'reconnect.min_backoff': 'reconnect.min_backoff_s',
    'reconnect.max_backoff': 'reconnect.max_backoff_s',
    'diagnostics_period': 'diagnostics_rate_hz (= 1 / diagnostics_period)',
    # calibration files (joints.<name>, defaults)
    'max_speed_rad_s': 'servo_max_speed_rad_s',
    # snake-sim, snake-replay, snake-gait-demo
    '--alpha': '--alpha-deg', '--winding': '--winding-deg', '--gamma': '--gamma-deg',
    '--g': '--correction-gain', '--h': '--correction-phase',
    '--omega-accel': '--omega-accel-rad-s2', '--alpha-rate': '--alpha-rate-rad-s',
    '--duration': '--duration-s', '--start-heading': '--start-heading-deg',
    '--physics-rate': '--physics-rate-hz', '--command-rate': '--command-rate-hz',
    '--servo-speed': '--servo-max-speed-rad-s', '--servo-torque': '--servo-max-torque-n-m',
    '--camera-size': '--camera-size-px', '--camera-fov': '--camera-hfov-deg',
    '--camera-rate': '--camera-rate-hz', '--command-timeout': '--command-timeout-s',
    '--extrapolation': '--extrapolation-s', '--start-offset': '--start-offset-s',
    '--tail': '--tail-s',
    # snake-seek-pick
    '--height': '--height-m', '--width': '--width-m',
    # snake-urdf
    '--spacing': '--spacing-m', '--segment-mass': '--segment-mass-kg',
    '--joint-limit': '--joint-limit-deg',
}


def renamed_message(old: str, what: str = '') -> str:
    """Return the error for the old name old ('' if it is not one): what, it, and the new."""
    new = RENAMED.get(old)
    if new is None:
        return ''
    return f'{what}{old} was renamed: use {new}'
