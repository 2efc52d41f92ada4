# Head correction (g, h) over alpha (rows) and omega (columns), written by
# snake-tune --table (the harmonic terms by --third and --turning); read by
# the gait node in head_correction: tuned. provenance: how to regenerate it.
generated_by: snake-tune --table
date: '2026-12-25'
backend: pybullet
ground: wheels
objective: L6 norm of the head yaw rate over steady cycles (snake_sim.tuning.tune)
n_segments: 9
kn: 1.0
beta_rad: 0.6981317007977318
alpha_rad: [0.35816265655054963, 0.5372439848258245, 0.7163253131010993]
omega_rad_s: [1.5707963267948966, 2.356194490192345, 3.141592653589793, 3.9269908169872414, 4.71238898038469]
g:
- [1.00949, 1.0777, 1.0068, 1.045, 1.02086]
- [1.07477, 1.01566, 1.0375, 0.99414, 0.96644]
- [1.06737, 1.02987, 0.94938, 0.97281, 0.95312]
h:
- [8.03203, 7.91719, 7.77812, 7.75, 7.70938]
- [8.21094, 8.06807, 8.05, 8.07656, 8.00176]
- [8.28486, 8.31755, 8.1875, 8.11719, 8.0875]
runs:
- [24, 24, 24, 24, 24]
- [24, 24, 24, 24, 24]
- [24, 24, 24, 24, 24]
peak_deg_s:
- [9.97, 18.44, 14.923, 18.448, 20.661]
- [15.072, 22.653, 21.292, 19.578, 20.323]
- [16.736, 23.768, 20.899, 20.91, 32.865]
rms_deg_s:
- [4.309, 6.289, 6.109, 7.029, 8.161]
- [7.04, 8.32, 9.555, 9.437, 9.786]
- [7.801, 10.85, 11.394, 12.104, 14.772]
objective_deg_s:
- [5.9531, 9.629, 9.1398, 10.9848, 12.2903]
- [9.023, 11.9743, 12.1469, 11.8201, 12.099]
- [10.1414, 14.5554, 13.809, 14.6328, 19.4773]
total_runs: 360
wall_time_s: 704.5
sim_params:
  n_segments: 9
  spacing_m: 0.11
  segment_length_m: 0.1
  segment_width_m: 0.06
  segment_height_m: 0.05
  segment_mass_kg: 0.2
  joint_limit_rad: 1.5707963267948966
  physics_rate_hz: 240.0
  solver_iterations: 10
  ground: wheels
  wheel_lateral_damping_n_s_m: 30.0
  wheel_lateral_mu: 1.0
  wheel_rolling_mu: 0.05
  wheel_rolling_v0_m_s: 0.01
  ground_friction: 0.5
  servo_max_speed_rad_s: 6.0
  servo_max_torque_n_m: 1.0
  servo_kp_per_s: 48.0
  servo_velocity_feedforward: false
  servo_deadband_rad: 0.0
  servo_profile: hs422
  imu_rate_hz: 100.0
  imu_latency_s: 0.0
  gyro_noise_rad_s: 0.0
  gyro_bias_rad_s: 0.0
  gyro_bias_walk_rad_s_per_sqrt_s: 0.0
  imu_orientation: exact
  sensor_seed: 0
  objects: []
  start_x_m: 0.0
  start_y_m: 0.0
  start_heading_rad: 0.0
  camera_width_px: 160
  camera_height_px: 120
  camera_hfov_rad: 1.0088003076527223
  camera_rate_hz: 30.0
  camera_near_m: 0.02
  camera_far_m: 30.0
gait: {n_segments: 9, kn: 1.0, beta_rad: 0.6981317007977318, alpha_rate_rad_s: 0.5, omega_accel_rad_s2: 2.0,
  gamma_rate_rad_s: 0.5, servo_max_speed_rad_s: 6.0, joint_limit_rad: 1.5707963267948966}
provenance:
  gh:
    command: snake-tune --table --pipeline --actuation ssc32 --baud 115200 --sim servo_profile=hs422
      --jobs 1 --quiet --out /tmp/tunerp/n9_kn1_ssc32_hs422.yaml
    date: '2026-12-25T01:32:28+00:00'
    git_revision: 0dd9952828e8659f78e18932050fbc35ec146a28
    versions: {python: 3.11.7, numpy: 2.4.6, scipy: 1.17.1, pybullet: 3.2.7, snake_robot: 0.1.0}
    terms: [gh]
    jobs: 1
    cells: 15
    runs: 360
    wall_time_s: 704.5
    cpu_time_s: 459.6
    load_average_at_end: [9.31, 7.83, 6.47]
    tuner:
      max_runs: 24
      harmonic_max_runs: 12
      cycles: 3.0
      xatol: 0.005
      fatol: 0.05
      step: [0.06, 0.2]
      turn_gamma_rad: 0.17453292519943295
      pipeline: true
      actuation: ssc32
      actuation_baud: 115200
    seeds: 'every cell on its own: (g, h) from the kinematic (1, kinematic_h), each harmonic term from
      one run without it'
