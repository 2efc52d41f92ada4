<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>snake_robot</name>
  <version>0.1.0</version>
  <description>
    Serpentine and caterpillar gaits for modular snake robots (Hirose's serpenoid law with a
    head correction that steadies the head camera), a PyBullet simulation, and a serial
    hobby-servo driver.
  </description>
  <maintainer email="maintainers@users.noreply.snakerobot.example">snake_robot maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every ROS package the nodes, launch files and tests import. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <!-- gait_node asks the controller_manager whether its controller is active (with
       controller_manager set; ros2_control:=true). The rest of ros2_control (controller_manager,
       the controllers, a topic-based hardware system) only ros2_control:=true needs:
       docs/ros2_control.md. -->
  <exec_depend>controller_manager_msgs</exec_depend>
  <exec_depend>tf2_ros_py</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <!-- snake-sim's bags and snake-replay (imported only where a bag is read or written:
       sim_node runs without it). -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- PyAV writes the videos as H.264, which browsers play: pip install av (its wheels
       carry FFmpeg with libx264); without it they are MPEG-4 Part 2, after a warning. The
       report-page test speaks to Chromium through websocket-client: pip install
       websocket-client (and apt install chromium), or it skips. -->
  <!-- Used by the launch files. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>joy</exec_depend>
  <exec_depend>rviz2</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-mypy</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <!-- test/ros (make test-ros): the launch files under launch_testing, ros2 CLI and bags. -->
  <test_depend>launch_testing</test_depend>
  <test_depend>launch_testing_ros</test_depend>
  <test_depend>ros2cli</test_depend>
  <test_depend>ros2bag</test_depend>
  <test_depend>ros2lifecycle</test_depend>
  <test_depend>ros2param</test_depend>
  <test_depend>rosbag2_storage_mcap</test_depend>
  <test_depend>teleop_twist_joy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
