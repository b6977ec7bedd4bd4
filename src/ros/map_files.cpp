#include "omni_topo_slam/ros/map_files.h"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam_ros
{
namespace fs = std::filesystem;
using omni_topo_slam::concat;

namespace
{
/// SQLite's side files of a database in WAL mode.
const std::vector<std::string> kSideFiles = { "-wal", "-shm" };

std::string environment(const char* name)
{
  const char* value = std::getenv(name);
  return value ? value : "";
}

bool startsWith(const std::string& text, const std::string& prefix)
{
  return text.compare(0, prefix.size(), prefix) == 0;
}

/// `rest` (after a prefix) appended to `base`: "" or "/..." only, so $ROS_HOMEX stays as it is.
bool joinable(const std::string& rest)
{
  return rest.empty() || rest.front() == '/';
}
}  // namespace

std::string rosHome()
{
  const std::string home = environment("ROS_HOME");
  if (!home.empty())
    return home;
  return (fs::path(environment("HOME")) / ".ros").string();
}

std::string expandPath(const std::string& text)
{
  for (const std::string prefix : { "${ROS_HOME}", "$ROS_HOME" })
    if (startsWith(text, prefix) && joinable(text.substr(prefix.size())))
      return rosHome() + text.substr(prefix.size());
  if (startsWith(text, "~") && joinable(text.substr(1)))
    return environment("HOME") + text.substr(1);
  return text;
}

std::string setDatabaseAside(const std::string& path, std::time_t now)
{
  const fs::path original(path);
  char stamp[32];
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", &utc);
  const std::string stem = (original.parent_path() / original.stem()).string() + "-" + stamp;
  std::string target;
  std::error_code ec;
  for (int n = 0;; ++n)
  {
    target = stem + (n == 0 ? "" : concat("-", n)) + original.extension().string();
    bool taken = fs::exists(target, ec);
    for (const auto& side : kSideFiles)
      taken = taken || fs::exists(target + side, ec);
    if (!taken)
      break;
  }
  // The database first: if that fails nothing has moved; side files follow their database.
  fs::rename(path, target, ec);
  if (ec)
    throw std::runtime_error(concat("cannot move '", path, "' aside to '", target, "': ", ec.message()));
  for (const auto& side : kSideFiles)
  {
    if (!fs::exists(path + side, ec))
      continue;
    fs::rename(path + side, target + side, ec);
    if (ec)
      throw std::runtime_error(concat("moved '", path, "' to '", target, "' but not its '", side,
                                      "' file: ", ec.message(), "; move it beside '", target, "' by hand"));
  }
  return target;
}

std::string labelProblem(const std::string& label)
{
  if (label.size() > kMaxLabelBytes)
    return concat("the label is ", label.size(), " bytes long, more than the ", kMaxLabelBytes, " a label may have");
  for (const char c : label)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return concat("the label holds a control character (code ", static_cast<int>(static_cast<unsigned char>(c)),
                    "): labels are one line of text");
  return "";
}

std::string resolveMapPath(const std::string& path, const std::string& folder, bool allow_any, std::string& problem)
{
  problem.clear();
  if (path.empty())
  {
    problem = "empty path";
    return "";
  }
  std::error_code ec;
  fs::path requested(path);
  if (requested.is_relative())
    requested = fs::path(folder) / requested;
  const fs::path resolved = fs::weakly_canonical(fs::absolute(requested, ec), ec);
  if (ec)
  {
    problem = concat("cannot resolve '", path, "': ", ec.message());
    return "";
  }
  if (allow_any)
    return resolved.string();
  const fs::path root = fs::weakly_canonical(fs::absolute(folder, ec), ec);
  // Inside: every component of the folder, then at least one more.
  auto r = root.begin();
  auto p = resolved.begin();
  for (; r != root.end() && p != resolved.end() && *r == *p; ++r, ++p)
  {
  }
  const bool inside = r == root.end() && p != resolved.end() && !p->empty();
  if (ec || !inside)
  {
    problem = concat("'", path, "' is outside the map folder '", root.string(),
                     "' (~map_folder): give a file name in it, or set ~allow_any_path to use any path");
    return "";
  }
  return resolved.string();
}

}  // namespace omni_topo_slam_ros
