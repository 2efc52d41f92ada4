# driver_node parameters (docs/driver.md has the full table with defaults, units and ranges).
# Only what differs from those defaults goes here, each with the reason (test/test_config_files.py
# refuses a restated default or an unknown name): the section is empty, driver_node runs on
# its defaults (port /dev/ttyUSB0, protocol ssc32 at 115200 bit/s; better a
# /dev/serial/by-id/usb-FTDI_... port, stable across replugs).
# Keyed /**/driver_node so it matches under any namespace (robot.launch.py loads it before
# params_file). By hand: ros2 run snake_robot driver_node --ros-args --params-file
# config/driver.yaml
/**/driver_node:
  ros__parameters: {}
