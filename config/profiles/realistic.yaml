# The realistic head IMU and servo profile of issue 9 (docs/simulation.md, "Sensor model"):
# gait_node at 50 Hz (its default rate_hz), head IMU at 100 Hz delivered 30 ms after each
# sample, gyro white noise 0.01 rad/s per sample, a constant gyro bias of 0.02 rad/s, no
# orientation (a bare 6-axis part), the gyro's 42 Hz low-pass filter (the MPU-6050's
# DLPF_CFG = 3, RM-MPU-6000A-00 rev 4.2 register 26: what a 100 Hz output is set up with,
# below its 50 Hz Nyquist), and (issue 17) the Hiwonder LX-16A bus servo model of
# snake_sim.physics.servo_model: 0.24 deg resolution and deadband, 0.5 deg backlash (an
# estimate), 6.5 rad/s no-load, 1.67 N m stall (docs/hardware.md). One source for both paths:
#   sim_node:   --params-file config/snake.yaml --params-file config/profiles/realistic.yaml
#   in process: SimParams.profile('realistic'); snake_sim.evaluation.pipeline --profile realistic
/**/sim_node:
  ros__parameters:
    imu_rate_hz: 100.0
    imu_latency_s: 0.03
    imu_bandwidth_hz: 42.0
    gyro_noise_rad_s: 0.01
    gyro_bias_rad_s: 0.02
    gyro_bias_walk_rad_s_per_sqrt_s: 0.0
    imu_orientation: absent
    servo_max_speed_rad_s: 6.0
    servo_deadband_rad: 0.0
    servo_profile: lx16a
