# For rostests that start launch/topo_slam.launch: everything at its default, but no database,
# so that no test writes a map to ROS_HOME.
database: ""
