# The whole topological map (latched on ~map, re-sent whenever it changes).
std_msgs/Header header          # stamp of the last processed frame; frame_id = ~map_frame
Place[] places                  # every place, ordered by id
PlaceEdge[] edges               # every edge, ordered by (a, b)
int64 frames_processed          # frames assigned to places so far
int32 current_place             # place of the last processed frame (-1 if none)
