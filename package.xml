<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>delfly_avoid</name>
  <version>0.1.0</version>
  <description>
    Obstacle avoidance for the DelFly II flapping-wing MAV from its onboard camera:
    the appearance variation cue (texton entropy), optic-flow time-to-impact, the
    rudder-control state machine and a MAVLink bridge to the ground-station radio
    (de Croon et al., "The Appearance Variation Cue for Obstacle Avoidance").
  </description>
  <maintainer email="delfly-avoid@example.com">delfly_avoid developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- launch/*.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rosdep keys of rosdistro's rosdep/python.yaml: pymavlink and rosbags come from pip -->
  <exec_depend>python3-pymavlink-pip</exec_depend>
  <!-- pymavlink opens a serial radio (/dev/ttyUSB0) with pyserial -->
  <exec_depend>python3-serial</exec_depend>
  <!-- bag_recorder and evaluate_cues read and write rosbag2 bags with rosbags -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- the demo's and evaluate_cues' figures; the simulator's bundled photographs -->
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-skimage</exec_depend>
  <!-- evaluate_cues: ROC / AUC (scikit-learn), ranks (scipy), progress bars -->
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- CPU and RSS figures: tools/bench_pipeline (and the fault suite) -->
  <exec_depend>python3-psutil</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
