/**
 * @file temp_folder.h
 * @brief A fresh temporary folder for a test, removed with its content when it goes out of scope.
 */
#pragma once

#include <stdlib.h>

#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>

namespace omni_topo_slam
{
namespace test_support
{
/**
 * @brief A folder made by mkdtemp under the system's temporary folder (unique across processes
 * and tests), removed at destruction even if a test took away its write permission.
 */
class TempFolder
{
public:
  explicit TempFolder(const std::string& prefix = "omni_topo_test")
  {
    std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "_XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr)
      throw std::runtime_error("cannot create a temporary folder from " + pattern);
    path_ = pattern;
  }
  ~TempFolder()
  {
    std::error_code ec;
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all, std::filesystem::perm_options::add, ec);
    std::filesystem::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  /// The path of `name` inside the folder.
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  /// Names of the entries in the folder.
  std::set<std::string> entries() const
  {
    std::set<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_))
      names.insert(e.path().filename().string());
    return names;
  }

private:
  std::filesystem::path path_;
};
}  // namespace test_support
}  // namespace omni_topo_slam
