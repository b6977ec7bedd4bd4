# omni_topo_slam parameters: every key, its default, unit and meaning.
# Load into the node's private namespace (launch/topo_slam.launch does) or pass to
# topo_slam_offline --config. Regenerate with: topo_slam_offline --dump-config

# --- Features: MSER regions described by upright SIFT
# features are extracted on the frame resized to this width (0 = as is) [px]; range 0 .. 16384
feature_width: 1024
# MSER stability step [grey levels]; range 1 .. 255
feature_mser_delta: 5
# smallest MSER region at the feature scale [px]; range 1 .. 1e+06
feature_mser_min_area: 30
# largest MSER region as a fraction of the image area [fraction]; range 1e-05 .. 1
feature_mser_max_area: 0.015
# MSER maximal relative area variation [ratio]; range 0.01 .. 10
feature_mser_max_variation: 0.25
# MSER steps stay at least this many times the noise of the frame's flattest areas, by bounding the equalisation's gain or raising the step (0 = off) [noise sigmas]; range 0 .. 100
feature_mser_noise_floor: 0.8
# MSER stability step of a second, finer pass on frames with few features (0 = no second pass) [grey levels]; range 0 .. 255
feature_mser_fine_delta: 3
# smallest MSER region of the second pass, at the feature scale [px]; range 1 .. 1e+06
feature_mser_fine_min_area: 10
# the second pass runs when the first keeps fewer features than this (0 = never) [count]; range 0 .. 1e+06
feature_mser_fine_below: 150
# frames where less than this share of 24 px blocks (per 1024 px of width) shows structure get only the finer pass (0 = always the first pass first) [fraction]; range 0 .. 1
feature_mser_fine_texture: 0.55
# keep at most this many features per frame (0 = all) [count]; range 0 .. 1e+06
feature_max_count: 1500
# contrast-normalise the grey image before MSER
feature_equalize: true
# contrast limit of the equalisation, bounds the gain on dark frames (0 = unlimited) [ratio]; range 0 .. 100
feature_equalize_clip: 2
# rows at the bottom of the panorama without features (ground, robot body) [fraction]; range 0 .. 0.9
feature_mask_bottom: 0.3
# SIFT on each region's affine-normalised patch (false: an upright circle on the image)
feature_affine_patches: true

# --- Segmentation: JSEG colour-texture regions
# group features by JSEG colour-texture region
segmentation_enabled: true
# JSEG runs on the frame resized by this (of feature_width, for a wider frame) [ratio]; range 0.05 .. 1
segmentation_scale: 0.25
# colour-quantisation merge threshold (0 = automatic) [squared LUV distance]; range 0 .. 600
segmentation_quantize_threshold: 0
# most colour classes after quantisation [count]; range 2 .. 64
segmentation_max_classes: 32
# J-image scales counted down from the starting scale (0 = automatic = 1) [count]; range 0 .. 6
segmentation_num_scales: 0
# peer-group filter window (0 = off, else 3, 5 or 7) [px]; range 0 .. 7
segmentation_peer_group_window: 3
# adjacent regions closer than this are merged [histogram distance]; range 0 .. 1.5
segmentation_merge_threshold: 0.4

# --- Matching: FLANN KD-tree over 128-D SIFT descriptors
# largest descriptor distance of a tentative match [SIFT L2]; range 1 .. 2000
match_max_distance: 250
# Lowe ratio test (1 = off) [ratio]; range 0.1 .. 1
match_ratio: 0.8
# randomised KD-trees in the FLANN index [count]; range 1 .. 32
match_kdtree_trees: 4
# leaves visited per FLANN query [count]; range 1 .. 4096
match_kdtree_checks: 64
# leaves visited per query of the place index that ranks candidate places [count]; range 1 .. 4096
match_rank_checks: 64
# views per place in the index that ranks candidate places: the representative and the members that bound the place [count]; range 1 .. 100
match_rank_views: 4

# --- Outlier rejection: Graph Transformation Matching
# remove outlier matches with Graph Transformation Matching
gtm_enabled: true
# neighbours per vertex of the GTM K-NN graphs [count]; range 1 .. 50
gtm_k: 5
# GTM distance threshold: median or mean of pair distances; one of: median, mean
gtm_threshold: median
# GTM K-NN graph: directed (GTM paper) or undirected; one of: directed, undirected
gtm_adjacency: undirected
# GTM graphs: one per region of the frame, or one over all matches; one of: region, all
gtm_grouping: region
# region groups with fewer matches are dropped [count]; range 0 .. 1e+06
gtm_min_matches: 10

# --- Panoramic verification: one azimuth shift (the heading change) up to parallax
# count only matches that agree on one azimuth shift (the heading change) up to parallax
verify_enabled: true
# azimuth residual a verified match may have [deg]; range 0.1 .. 90
verify_azimuth_tolerance: 6
# share of the image height a verified match's row may move [fraction]; range 0.001 .. 1
verify_vertical_tolerance: 0.08
# largest azimuth parallax of the translation term (0 = a pure shift) [deg]; range 0 .. 90
verify_max_parallax: 15
# verify the tentative matches before GTM (else GTM's survivors)
verify_before_gtm: false
# share of the frame's textured 30-degree azimuth sectors that must hold a verified match, else the place does not match (0 = off) [fraction]; range 0 .. 1
verify_min_coverage: 0

# --- Topological map (Valgren's representatives)
# join a place if C(frame, representative) >= this [similarity]; range 0 .. 1
map_join_threshold: 0.08
# recompute the representative when this <= C <= N_R [similarity]; range 0 .. 1
map_recompute_threshold: 0.05
# frames with fewer features stay in the current place [count]; range 0 .. 1e+06
map_min_features: 40
# members per place kept for representative updates [count]; range 1 .. 10000
map_max_member_features: 12
# places verified per frame, ranked by index votes (0 = all) [count]; range 0 .. 1e+06
map_max_candidates: 8
# other places verified even when the current place matches (0 = only when it fails) [count]; range 0 .. 1e+06
map_revisit_candidates: 2
# consecutive frames that must agree before a jump to a place that is not a neighbour of the current one (1 = at once) [count]; range 1 .. 100
map_loop_consistency: 2
# members that bound the current place (its views) compared when its representative fails (0 = representative only) [count]; range 0 .. 10000
map_member_checks: 3
# joining the current place through a member needs C(frame, representative) >= this * map_join_threshold [ratio]; range 0 .. 1
map_member_anchor: 0.5
# a matching place last visited this long before the current place was opened wins over it (0 = only if more similar) [s]; range 0 .. 1e+06
map_established_gap: 15
# a matching neighbour of the current place is chosen unless a jump elsewhere is this many times more similar (1 = the most similar wins) [ratio]; range 1 .. 100
map_jump_margin: 1.25
# a jump to a place that is not a neighbour (and a "where am I" answer) needs verified matches in this share of the frame's textured 30-degree azimuth sectors (0 = off) [fraction]; range 0 .. 1
map_loop_min_coverage: 0.5
# merge a place opened on this visit into the established place a frame finds it duplicates
map_absorb_duplicates: true
# a loop closure after which the route leaves the known places and stays out this long is withdrawn: its frames become places of their own (0 = never) [s]; range 0 .. 1e+06
map_loop_audit_time: 0
# the image x axis wraps (360 degree panorama)
panorama_wrap: true

# --- Runtime: frame skipping, mode, database
# process one frame in n [count]; range 1 .. 1e+06
process_every_n: 1
# mapping: frames build the map; localization: each frame is only recognised (best place, or unknown below map_join_threshold) on the map of the database, which is opened read-only; ~set_mode switches; one of: mapping, localization
mode: "mapping"
# SQLite map file, continued if it exists; $ROS_HOME is ROS's home folder (ROS_HOME, else .ros in the home folder), ~ the home folder (empty = memory only: the map is lost at exit)
database: "$ROS_HOME/omni_topo_slam/map.db"
# start a new map: an existing database is renamed to <name>-<UTC time>.db beside it, nothing is deleted
new_map: false
# localise on the database without writing it
read_only: false
# size the database may grow to, then it is treated as a full disk (0 = no bound) [MB]; range 0 .. 1e+09
database_max_mb: 0
# each kept member (every representative) is stored with a JPEG picture this wide, for ~get_place_image (0 = no pictures) [px]; range 0 .. 4096
thumbnail_width: 320

# --- Node (ROS): input, tf, map services, diagnostics
# input: raw reads sensor_msgs/Image on image, compressed reads sensor_msgs/CompressedImage on image/compressed (formerly 'transport', still read); one of: raw, compressed
image_transport: "raw"
# process at most this many frames per second of image stamps, skipping the others (0 = no bound) [Hz]; range 0 .. 1000
max_rate_hz: 0
# frames waiting for the worker; the oldest is dropped [count]; range 1 .. 1000
queue_size: 5
# tf frame of place poses (empty = no tf)
map_frame: ""
# robot frame looked up in map_frame
base_frame: ""
# wait for a transform at a frame's stamp [s]; range 0 .. 10
tf_timeout: 0.1
# tf frame broadcast (latched, /tf_static) at the current place, child of map_frame or of 'map' without tf, for rviz to follow (empty = none)
place_frame: "topo_slam_place"
# ~save_map and ~load_map read and write only in this folder (relative paths are taken in it); $ROS_HOME and ~ as for database
map_folder: "$ROS_HOME/omni_topo_slam"
# ~save_map and ~load_map may also use absolute paths outside map_folder (any file the node can write)
allow_any_path: false
# /diagnostics is WARN while images arrive slower than this (stamps' clock; 0 = no bound) [Hz]; range 0 .. 1000
diagnostics_min_rate_hz: 1
# /diagnostics is WARN while images arrive faster than this (0 = no bound) [Hz]; range 0 .. 1e+06
diagnostics_max_rate_hz: 0
# /diagnostics is WARN when a frame is processed more than this after its stamp (the node lags) [s]; range 0.01 .. 3600
diagnostics_max_delay: 2
