# One place of a route (GetRoute).
int32 place                     # place id
string label                    # its label ("" if none)
bool has_pose                   # true if pose holds the place's pose
geometry_msgs/Pose pose         # the representative's pose in the map frame (valid if has_pose)
int32 traversals                # how often the robot drove the edge from the previous step (0 for the start)
