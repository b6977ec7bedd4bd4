# The decision taken for one processed frame (published on ~place, one per frame); in
# localisation mode, the place the frame was recognised as.
std_msgs/Header header          # the image's header (stamp and frame_id)
int64 frame                     # frame index: 0-based position of the image in the input stream
int32 place                     # place the frame was assigned to
bool new_place                  # true if the frame opened a new place
bool loop_closure               # true if the frame joined a known place other than the previous one
bool low_confidence             # true if too few features: kept in the current place
bool localization               # true: ~mode localization; place is the best match (-1: unknown, no place
                                # reaches ~map_join_threshold), similarity its C; the map was not changed
float64 similarity              # C(frame, representative of place), 0..1
int32 num_regions               # JSEG regions in the frame
int32 num_features              # features (MSER + SIFT) in the frame
int32 num_tentative             # tentative descriptor matches with the chosen representative
int32 num_inliers               # matches surviving GTM and the panoramic verification with it
float64 relative_heading        # rad in (-pi, pi]: heading of the frame relative to compared_frame's
                                # (positive: turned left, counter-clockwise, for panoramas whose x
                                # runs left to right); NaN for a new place or when unknown
int64 compared_frame            # the map frame similarity and heading refer to: the place's
                                # representative or a member that bounds it; -1 for a new place
int32 num_compared              # representatives compared with the frame
string[] stage_names            # pipeline stages, in order (e.g. "segmentation", "features")
float64[] stage_ms              # milliseconds spent in stage_names[i]
float64 total_ms                # milliseconds for the whole frame
int64 rejected_frames           # frames rejected as malformed since the node started
int64 dropped_frames            # frames dropped because the processing queue was full
int64 unsaved_frames            # frames mapped in memory but not in ~database because writing it fails
                                # (this frame among them when > 0; see /diagnostics); 0 when every
                                # frame is stored or there is no database
