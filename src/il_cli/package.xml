<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>il_cli</name>
  <version>0.1.0</version>
  <description>The il user command line (il): runs matches, players and tools on top of il_sim and il_skills.</description>
  <maintainer email="il@example.org">il team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>il_msgs_py</exec_depend>
  <exec_depend>il_sim</exec_depend>
  <exec_depend>il_skills</exec_depend>
  <exec_depend>il_individual</exec_depend>
  <exec_depend>il_team</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
