<?xml version="1.0"?>
<package format="3">
  <name>omni_topo_slam</name>
  <version>0.1.0</version>
  <description>
    Online topological SLAM from a 360-degree panoramic camera: every frame is assigned to a
    known place or opens a new one (JSEG regions, MSER+SIFT features, FLANN matching, Graph
    Transformation Matching, Valgren's incremental topological map), with a persistent SQLite
    map, a localisation mode, rviz markers and "where am I" / route services.
  </description>
  <maintainer email="maintainers@omni-topo-slam.invalid">omni_topo_slam maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <!-- The catkin packages of CMakeLists.txt's OMNI_TOPO_CATKIN_DEPENDS (built against and exported). -->
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <!-- System libraries of the core and the tools. -->
  <depend>libopencv-dev</depend>
  <depend>eigen</depend>
  <depend>sqlite3</depend>
  <depend>yaml-cpp</depend>
  <depend>nlohmann-json-dev</depend>
  <depend>boost</depend>

  <!-- Run by the launch files and scripts: rviz.launch starts rviz, bag.launch rosbag play (above),
       scripts/screenshot reads the map with rospy. -->
  <exec_depend>rviz</exec_depend>
  <exec_depend>rospy</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>gtest</test_depend>
  <!-- The photographs the tests and the synthetic worlds use: /usr/share/backgrounds/mate (unit
       tests, campus and corridors) and /usr/share/backgrounds from lomiri-wallpapers-16.04
       (test_real_photos, the museum). Debian package names: rosdep has no keys for them, so
       rosdep install must be told to skip them (its skip-keys option); scripts/setup installs
       them with apt-get. -->
  <test_depend>mate-backgrounds</test_depend>
  <test_depend>lomiri-wallpapers-16.04</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
