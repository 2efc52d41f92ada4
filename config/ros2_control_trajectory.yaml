# gait_node's stream as trajectory segments (ros2_control_stream:=trajectory of
# sim.launch.py and robot.launch.py; docs/ros2_control.md): the launch files give gait_node
# this file after the controllers file. gait_node pauses while gait_trajectory_controller is
# not active.
/**/gait_node:
  ros__parameters:
    # A segment per tick, which the controller samples at every update.
    trajectory_topic: gait_trajectory_controller/joint_trajectory
