/**
 * @file map_json.h
 * @brief The map JSON interchange format ("omni_topo_slam/map", version 1; see doc/persistence.md).
 *
 * {"format": "omni_topo_slam/map", "version": 1,
 *  "nodes":  [{"id": 0, "representative": 7, "members": [0, 1, 2, 7], "min_similarity": 0.31,
 *              "label": "", "session": 0, "pose": {"x": .., "y": .., "yaw": ..}}],
 *  "edges":  [[0, 1]],
 *  "edge_traversals": [3],
 *  "frames": [{"frame": 0, "stamp": 1290000000.2, "node": 0, "similarity": 1.0, ...}]}
 *
 * Readers must accept the minimal form (only the required keys, doc/persistence.md); optional keys are
 * "label", "session", "pose", "edge_traversals" and the per-frame extras.
 */
#pragma once

#include <string>

#include "omni_topo_slam/core/mapping/map_snapshot.h"

namespace omni_topo_slam
{
/// Serialises a map to JSON text.
std::string mapToJson(const MapSnapshot& map);

/// Parses JSON text. @throws std::runtime_error naming what is wrong (not JSON, wrong format
/// tag or version, a missing key, a member that is not a frame).
MapSnapshot mapFromJson(const std::string& text);

/// Writes atomically: a temporary file beside `path`, then rename. @throws std::runtime_error.
void writeMapJson(const MapSnapshot& map, const std::string& path);

/// Reads a file. @throws std::runtime_error naming the file and the problem.
MapSnapshot readMapJson(const std::string& path);

}  // namespace omni_topo_slam
