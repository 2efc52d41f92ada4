# gait_node's stream as forward commands (ros2_control_stream:=forward of sim.launch.py and
# robot.launch.py; docs/ros2_control.md): the launch files give gait_node this file after
# the controllers file. gait_node pauses while forward_position_controller is not active.
/**/gait_node:
  ros__parameters:
    # The gait's positions and velocities, each update sending the newest tick's as they are.
    forward_command_topic: forward_position_controller/commands
    forward_velocity_topic: forward_velocity_controller/commands  # with the positions
