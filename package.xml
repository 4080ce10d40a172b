<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bipedplan</name>
  <version>0.2.0</version>
  <description>
    Centre-of-mass and zero-moment-point trajectory planning for bipeds with the
    boundedness constraint of the linear inverted pendulum: online footstep adaptation
    and push recovery as a ROS 2 node.
  </description>
  <maintainer email="maintainers@bipedplan.invalid">bipedplan maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The project's addresses are not published yet: .invalid, like the maintainer's. -->
  <url type="website">https://bipedplan.invalid/</url>
  <url type="repository">https://bipedplan.invalid/bipedplan.git</url>
  <url type="bugtracker">https://bipedplan.invalid/issues</url>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- recorder, bag reading and plots: rosbags, and mcap through mcap-ros2-support -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- humanoid; mink and daqp (pip, the [humanoid] extra) have no rosdep keys -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <!-- humanoid videos: GIF through Pillow (a matplotlib dependency), MP4 through imageio -->
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-imageio</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-mujoco-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
