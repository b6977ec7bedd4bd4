# One place (node) of the topological map.
int32 id                        # place id, unique within the map
int64 representative            # frame index (0-based in the input stream) of the representative image
time representative_stamp      # header stamp of the representative image
int64[] members                 # frame indices of every image assigned to the place, ascending
time[] member_stamps            # header stamps of members[i], same order and length as members
float64 min_similarity          # N_R: similarity C of the representative to its least similar member (0..1)
bool has_pose                   # true if pose holds the representative's pose from tf
geometry_msgs/Pose pose         # representative's pose in the map frame (valid if has_pose)
string label                    # user label set through ~set_label ("" if none)
int32 session                   # mapping session that created the place (0 = first)
