# Parameters shared by every snake_robot node, and the gait node's settings.
# Only what differs from the code's defaults is here, each with the reason: every parameter,
# its default, unit and range is in the generated tables (README "gait_node parameters",
# docs/*.md; tools/param_tables.py), and test/test_config_files.py keeps this file to that.
# Sections use wildcards so the file works under any namespace (the launch files use `snake`).
# Floats are written as 0.0 (ROS parameters are typed: 0 would be an integer).
/**:
  ros__parameters:
    # Shared, so that every node agrees on the robot's size: set it here, once.
    n_segments: 9                 # rigid segments; joints per axis = n_segments - 1

/**/gait_node:
  ros__parameters:
    head_correction: tuned        # the launched robot keeps its head on course (default off)
