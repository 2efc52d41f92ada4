# ros2_control controllers for the snake (docs/ros2_control.md): the controller_manager of
# `ros2 launch snake_robot sim.launch.py ros2_control:=true` (and robot.launch.py), under the
# snake's namespace. The joint lists are the 16 joints of the 9-segment seed robot in the
# gait's order (every yaw, then every pitch: gait_node's controller_joints default); the
# launch files rewrite them for another n_segments. The URDF's <ros2_control> block
# (snake-urdf --ros2-control topic) gives every joint position and velocity command
# interfaces and position and velocity state interfaces.
/**/controller_manager:
  ros__parameters:
    # Hz. Every update the topic-based hardware sends the commands (stamped with this
    # update's time) to sim_node or driver_node, which follow each one along its velocity:
    # a gait tick is taken at the next update, at most one update period after it.
    update_rate: 100
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    # The gait's stream (gait_node trajectory_topic): a segment per gait tick, sampled at
    # every update (ros2_control_stream:=trajectory, the default).
    gait_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController
    # The gait's stream as forward commands (ros2_control_stream:=forward: gait_node
    # forward_command_topic and forward_velocity_topic): both active together, switched
    # together. Each update sends the newest tick's targets as they are.
    forward_position_controller:
      type: position_controllers/JointGroupPositionController
    forward_velocity_controller:
      type: forward_command_controller/ForwardCommandController
    # Posture moves (go home, go straight): switched in instead of the two above.
    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

/**/joint_state_broadcaster:
  ros__parameters:
    # Not on joint_states: sim_node and driver_node publish that topic (the hardware's
    # state); the broadcaster's copy goes to controller_manager's namespace.
    use_local_topics: true

/**/forward_position_controller:
  ros__parameters:
    joints: [joint_1_yaw, joint_2_yaw, joint_3_yaw, joint_4_yaw, joint_5_yaw, joint_6_yaw,
             joint_7_yaw, joint_8_yaw, joint_1_pitch, joint_2_pitch, joint_3_pitch,
             joint_4_pitch, joint_5_pitch, joint_6_pitch, joint_7_pitch, joint_8_pitch]

/**/forward_velocity_controller:
  ros__parameters:
    interface_name: velocity
    joints: [joint_1_yaw, joint_2_yaw, joint_3_yaw, joint_4_yaw, joint_5_yaw, joint_6_yaw,
             joint_7_yaw, joint_8_yaw, joint_1_pitch, joint_2_pitch, joint_3_pitch,
             joint_4_pitch, joint_5_pitch, joint_6_pitch, joint_7_pitch, joint_8_pitch]

/**/gait_trajectory_controller:
  ros__parameters:
    joints: [joint_1_yaw, joint_2_yaw, joint_3_yaw, joint_4_yaw, joint_5_yaw, joint_6_yaw,
             joint_7_yaw, joint_8_yaw, joint_1_pitch, joint_2_pitch, joint_3_pitch,
             joint_4_pitch, joint_5_pitch, joint_6_pitch, joint_7_pitch, joint_8_pitch]
    command_interfaces: [position, velocity]
    state_interfaces: [position, velocity]
    # The stream is the plan: a new segment starts from the last command, not from what the
    # servos report (open loop, no PID: the servos close their own loops).
    open_loop_control: true
    set_last_command_interface_value_as_state_on_activation: true
    # Every segment ends moving (the gait does not stop between ticks).
    allow_nonzero_velocity_at_trajectory_end: true
    interpolation_method: splines
    constraints:
      goal_time: 0.0                  # 0.0: no deadline check
      stopped_velocity_tolerance: 0.0

/**/joint_trajectory_controller:
  ros__parameters:
    joints: [joint_1_yaw, joint_2_yaw, joint_3_yaw, joint_4_yaw, joint_5_yaw, joint_6_yaw,
             joint_7_yaw, joint_8_yaw, joint_1_pitch, joint_2_pitch, joint_3_pitch,
             joint_4_pitch, joint_5_pitch, joint_6_pitch, joint_7_pitch, joint_8_pitch]
    # Position and velocity, like the forward pair: no PID (open loop on the servos), and
    # the velocity interface does not keep the gait's last velocity during a move.
    command_interfaces: [position, velocity]
    state_interfaces: [position, velocity]
    # Starts from the last command (the gait's last target), not the measured position: on
    # activation, and (open loop) every new trajectory, which without it would start from
    # the joints' state, a servo lag (more on a loaded machine) off the command.
    set_last_command_interface_value_as_state_on_activation: true
    open_loop_control: true
    allow_partial_joints_goal: true
    # Jazzy refuses a trajectory whose last point moves unless this is true (a streamed
    # gait point, or a posture move that hands over in motion).
    allow_nonzero_velocity_at_trajectory_end: true
    interpolation_method: splines
    constraints:
      goal_time: 0.0                  # 0.0: no deadline check
      stopped_velocity_tolerance: 0.0

# gait_node with ros2_control:=true (the launch files give it this file after params_file,
# then the stream's own file: config/ros2_control_trajectory.yaml or
# ros2_control_forward.yaml): paused while its stream's controller is not active (a posture
# move), resuming from joint_states at the servo speed.
/**/gait_node:
  ros__parameters:
    # joint_trajectory_controller commands its trajectory one update period ahead (it writes
    # the point for the next update): 1 / update_rate above, so that what each update sends
    # is the gait's target for the update's own time, which the hardware stamps it with.
    trajectory_stamp_offset_s: 0.01
    controller_manager: controller_manager
