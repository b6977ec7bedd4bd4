/**
 * @file map_files.h
 * @brief Where the node keeps its maps: ROS_HOME, the default database, setting an old database
 * aside for a new map, and which paths the map services may touch.
 */
#pragma once

#include <cstddef>
#include <ctime>
#include <string>

namespace omni_topo_slam_ros
{
/** @brief ROS's home folder: $ROS_HOME, else .ros in $HOME (as roslaunch and rosbag use it). */
std::string rosHome();

/**
 * @brief A path parameter as the node uses it: a leading `$ROS_HOME` or `${ROS_HOME}` becomes
 * rosHome(), a leading `~` the home folder; anything else is returned as it is.
 */
std::string expandPath(const std::string& text);

/**
 * @brief Moves the database `path` aside for a new map: renames it (and its -wal and -shm side
 * files, which may hold committed frames of a node that was killed) to `<stem>-<UTC time><ext>`
 * in the same folder (a suffix -1, -2 ... if that name is taken). Nothing is deleted.
 * @param now the time in the new name
 * @return the new name of the database
 * @throws std::runtime_error naming the file if it cannot be renamed (nothing is moved then)
 */
std::string setDatabaseAside(const std::string& path, std::time_t now);

/** @brief Longest label ~set_label accepts (bytes of UTF-8). */
constexpr std::size_t kMaxLabelBytes = 100;

/**
 * @brief Why `label` is refused as a place label, or "" if it is fine: longer than
 * kMaxLabelBytes, or holding a control character (a newline would break logs and tables).
 */
std::string labelProblem(const std::string& label);

/**
 * @brief The file a map service is to use for the requested `path`: a relative path is taken in
 * `folder`; the result is absolute, with `..` and symbolic links resolved. Unless `allow_any`,
 * it must lie inside `folder` (after the same resolution, so neither `..` nor a link leads out).
 * @param[out] problem why the path is refused ("" if it is not)
 * @return the resolved path, "" when refused
 */
std::string resolveMapPath(const std::string& path, const std::string& folder, bool allow_any, std::string& problem);

}  // namespace omni_topo_slam_ros
