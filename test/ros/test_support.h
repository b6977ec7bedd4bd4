/**
 * @file test_support.h
 * @brief Helpers shared by the rostest nodes: temporary folders, running the package's tools,
 * starting and stopping node processes, synthetic images, waiting for ROS answers.
 */
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <ros/service.h>
#include <rosgraph_msgs/Log.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/types.h"
#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/messages.h"

extern char** environ;

namespace omni_topo_slam_test
{
namespace fs = std::filesystem;

/** @brief A fresh folder under the system temporary directory, removed on destruction. */
class TempDir
{
public:
  explicit TempDir(const std::string& stem)
  {
    std::string pattern = (fs::temp_directory_path() / (stem + "_XXXXXX")).string();
    if (!::mkdtemp(pattern.data()))
      throw std::runtime_error("cannot create a temporary folder from " + pattern);
    path_ = pattern;
  }
  ~TempDir()
  {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string path() const { return path_.string(); }

private:
  fs::path path_;
};

/// Debian's ROS tools need Debian's python: put the system folders first for child processes.
inline std::string systemPathFirst()
{
  const char* path = std::getenv("PATH");
  return std::string("/usr/bin:/bin:") + (path ? path : "");
}

/// Runs `rosrun omni_topo_slam <tool> args...` and returns its exit status (-1 if it died).
inline int runTool(const std::string& tool, const std::vector<std::string>& args)
{
  std::string command = "PATH='" + systemPathFirst() + "' rosrun omni_topo_slam " + tool;
  for (const auto& a : args)
    command += " '" + a + "'";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/** @brief A child process (e.g. a topo_slam_node) started with posix_spawn. */
class Process
{
public:
  /// Starts `rosrun omni_topo_slam <executable> args...` (rosrun execs the binary: same pid);
  /// with a `log_file`, the process's stdout and stderr go to it. `env` holds extra
  /// NAME=value entries of the child's environment.
  Process(const std::string& executable, const std::vector<std::string>& args, const std::string& log_file = "",
          const std::vector<std::string>& env = {})
  {
    std::vector<std::string> argv_strings = { "/usr/bin/env", "PATH=" + systemPathFirst() };
    argv_strings.insert(argv_strings.end(), env.begin(), env.end());
    argv_strings.insert(argv_strings.end(), { "rosrun", "omni_topo_slam", executable });
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : argv_strings)
      argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    ::posix_spawn_file_actions_init(&actions);
    if (!log_file.empty())
    {
      ::posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    }
    const int error = ::posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    ::posix_spawn_file_actions_destroy(&actions);
    if (error != 0)
      throw std::runtime_error("cannot start " + executable);
  }
  ~Process()
  {
    if (pid_ > 0 && !exited_)
    {
      ::kill(pid_, SIGKILL);
      wait(std::chrono::seconds(5));
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  /// Sends a signal (SIGINT for a clean shutdown).
  void signal(int sig) { ::kill(pid_, sig); }

  /// Waits for the exit; returns the exit status, or -1 if it died by a signal or did not exit in time.
  int wait(std::chrono::duration<double> timeout)
  {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exited_ && std::chrono::steady_clock::now() < deadline)
    {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_)
      {
        exited_ = true;
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return exited_ ? status_ : -1;
  }
  bool exited() const { return exited_; }

private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = -1;
};

/**
 * @brief A topo_slam_node process named `name` reading `image_topic`, with private parameters
 * given as "key:=value". Its ROS_HOME (where the default database lives) is `ros_home`, or a
 * fresh temporary folder of its own when that is empty, so no test writes to the user's.
 */
class NodeProcess
{
public:
  NodeProcess(const std::string& name, const std::string& image_topic, const std::vector<std::string>& params,
              const std::string& log_file, const std::string& ros_home = "")
    : name_(name)
  {
    if (ros_home.empty())
      own_home_ = std::make_unique<TempDir>("ros_home");
    ros_home_ = ros_home.empty() ? own_home_->path() : ros_home;
    std::vector<std::string> args = { "__name:=" + name, "image:=" + image_topic };
    for (const auto& p : params)
      args.push_back("_" + p);
    process_ = std::make_unique<Process>("topo_slam_node", args, log_file,
                                         std::vector<std::string>{ "ROS_HOME=" + ros_home_ });
  }
  std::string service(const std::string& s) const { return "/" + name_ + "/" + s; }
  bool waitUntilUp() { return ros::service::waitForService(service("get_map"), ros::Duration(60)); }
  Process& process() { return *process_; }
  const std::string& rosHome() const { return ros_home_; }
  const std::string& name() const { return name_; }

private:
  std::string name_;
  std::unique_ptr<TempDir> own_home_;
  std::string ros_home_;
  std::unique_ptr<Process> process_;
};

/// The whole content of a file ("" if it cannot be read).
inline std::string readText(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// Spins the global callback queue until `done()` or the timeout; returns done().
inline bool spinUntil(const std::function<bool()>& done, std::chrono::duration<double> timeout)
{
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done() && std::chrono::steady_clock::now() < deadline && ros::ok())
  {
    ros::spinOnce();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

/**
 * @brief A textured BGR test image: random rectangles and ellipses of random colours on a
 * noisy background, so MSER finds features and every seed gives a different scene.
 */
inline cv::Mat texturedImage(int width, int height, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> colour(0, 255);
  cv::Mat image(height, width, CV_8UC3);
  cv::randu(image, cv::Scalar::all(60), cv::Scalar::all(200));
  cv::GaussianBlur(image, image, cv::Size(5, 5), 2.0);
  std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1), size(4, std::max(5, height / 4));
  for (int i = 0; i < 120; ++i)
  {
    const cv::Scalar c(colour(rng), colour(rng), colour(rng));
    const cv::Point p(x(rng), y(rng));
    if (i % 2)
      cv::rectangle(image, cv::Rect(p.x, p.y, size(rng), size(rng)), c, cv::FILLED);
    else
      cv::ellipse(image, p, cv::Size(size(rng), size(rng)), 0, 0, 360, c, cv::FILLED);
  }
  return image;
}

/**
 * @brief A panorama-like test scene with many features: texturedImage's background under 500
 * shapes of random colours and sizes over the whole frame, so that MSER finds a few hundred
 * regions and two seeds give two clearly different places.
 */
inline cv::Mat sceneImage(int width, int height, unsigned seed)
{
  cv::Mat image = texturedImage(width, height, seed);
  std::mt19937 rng(seed * 7919u + 13u);
  std::uniform_int_distribution<int> colour(0, 255), x(0, width - 1), y(0, height - 1),
      size(2, std::max(3, height / 10));
  for (int i = 0; i < 500; ++i)
  {
    const cv::Scalar c(colour(rng), colour(rng), colour(rng));
    const cv::Point p(x(rng), y(rng));
    if (i % 3 == 0)
      cv::rectangle(image, cv::Rect(p.x, p.y, size(rng), size(rng)), c, cv::FILLED);
    else
      cv::circle(image, p, size(rng), c, cv::FILLED);
  }
  return image;
}

/** @brief Collects what nodes log to /rosout. */
class RosoutLog
{
public:
  explicit RosoutLog(ros::NodeHandle& nh) : sub_(nh.subscribe("/rosout", 1000, &RosoutLog::callback, this)) {}
  /// Waits (spinning) for a message from `node` at `level` containing every one of `words`.
  bool waitFor(const std::string& node, std::uint8_t level, const std::vector<std::string>& words, double timeout_s)
  {
    return spinUntil([&] { return count(node, level, words) > 0; }, std::chrono::duration<double>(timeout_s));
  }
  /// Messages so far from `node` at `level` containing every one of `words`.
  int count(const std::string& node, std::uint8_t level, const std::vector<std::string>& words) const
  {
    int n = 0;
    for (const auto& m : messages_)
    {
      if (m.name != node || m.level != level)
        continue;
      if (std::all_of(words.begin(), words.end(),
                      [&](const std::string& w) { return m.msg.find(w) != std::string::npos; }))
        ++n;
    }
    return n;
  }
  std::string all() const
  {
    std::string text;
    for (const auto& m : messages_)
      text += m.name + ": " + m.msg + "\n";
    return text;
  }

private:
  void callback(const rosgraph_msgs::Log::ConstPtr& msg) { messages_.push_back(*msg); }

  ros::Subscriber sub_;
  std::vector<rosgraph_msgs::Log> messages_;
};

/** @brief Collects the PlaceEvents of one node. */
class EventLog
{
public:
  EventLog(ros::NodeHandle& nh, const std::string& topic) : sub_(nh.subscribe(topic, 1000, &EventLog::callback, this))
  {
  }
  /// Waits for an event of frame `frame` (true) or the timeout (false).
  bool waitFor(omni_topo_slam::FrameIndex frame, double timeout_s = 30.0)
  {
    return spinUntil([&] { return find(frame) != nullptr; }, std::chrono::duration<double>(timeout_s));
  }
  const omni_topo_slam::PlaceEvent* find(omni_topo_slam::FrameIndex frame) const
  {
    for (const auto& e : events_)
      if (e.frame == frame)
        return &e;
    return nullptr;
  }
  const std::vector<omni_topo_slam::PlaceEvent>& events() const { return events_; }
  std::size_t publishers() const { return sub_.getNumPublishers(); }

private:
  void callback(const omni_topo_slam::PlaceEvent::ConstPtr& msg) { events_.push_back(*msg); }

  ros::Subscriber sub_;
  std::vector<omni_topo_slam::PlaceEvent> events_;
};

/**
 * @brief Publishes sceneImage(width, height, seed) for each of `seeds` on `topic` (bgr8,
 * stamps `period_s` apart after `t0`) into the node `node` ("/name"), waiting for the event of
 * each; the k-th is expected as frame `first + k`. Returns the events, or an empty list after
 * adding a test failure when the node does not connect or an event does not come.
 */
inline std::vector<omni_topo_slam::PlaceEvent> playScenes(const std::string& node, const std::string& topic,
                                                          const std::vector<unsigned>& seeds,
                                                          omni_topo_slam::FrameIndex first, double t0 = 100.0,
                                                          double period_s = 1.0, int width = 512, int height = 155)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 10);
  EventLog events(nh, node + "/place");
  if (!spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)))
  {
    ADD_FAILURE() << node << " did not connect to " << topic;
    return {};
  }
  std_msgs::Header header;
  header.frame_id = "camera";
  for (std::size_t k = 0; k < seeds.size(); ++k)
  {
    header.stamp = ros::Time(t0 + period_s * static_cast<double>(k));
    pub.publish(omni_topo_slam_ros::imageFromCv(sceneImage(width, height, seeds[k]), header));
    if (!events.waitFor(first + static_cast<omni_topo_slam::FrameIndex>(k), 60.0))
    {
      ADD_FAILURE() << node << ": no event for frame " << first + static_cast<omni_topo_slam::FrameIndex>(k);
      return {};
    }
  }
  return events.events();
}

/** @brief Every diagnostic status published on /diagnostics (the latest 1000 at least). */
class DiagnosticsLog
{
public:
  explicit DiagnosticsLog(ros::NodeHandle& nh)
    : sub_(nh.subscribe("/diagnostics", 100, &DiagnosticsLog::callback, this))
  {
  }
  /// Waits for a status of `node` at `level` whose message holds every one of `words`.
  bool waitFor(const std::string& node, std::uint8_t level, const std::vector<std::string>& words, double timeout_s)
  {
    return spinUntil(
        [&] {
          for (const auto& s : statuses_)
            if (s.name.find(node) != std::string::npos && s.level == level &&
                std::all_of(words.begin(), words.end(),
                            [&](const std::string& w) { return s.message.find(w) != std::string::npos; }))
              return true;
          return false;
        },
        std::chrono::duration<double>(timeout_s));
  }
  /// The latest status of `node`, or nullptr.
  const diagnostic_msgs::DiagnosticStatus* last(const std::string& node) const
  {
    for (auto it = statuses_.rbegin(); it != statuses_.rend(); ++it)
      if (it->name.find(node) != std::string::npos)
        return &*it;
    return nullptr;
  }
  std::string all() const
  {
    std::string text;
    for (const auto& s : statuses_)
      text += s.name + " [" + std::to_string(s.level) + "] " + s.message + "\n";
    return text;
  }

private:
  void callback(const diagnostic_msgs::DiagnosticArray::ConstPtr& msg)
  {
    for (const auto& s : msg->status)
      statuses_.push_back(s);
    if (statuses_.size() > 2000)
      statuses_.erase(statuses_.begin(), statuses_.begin() + 1000);
  }

  ros::Subscriber sub_;
  std::vector<diagnostic_msgs::DiagnosticStatus> statuses_;
};

/// The values of a diagnostic status, by key.
inline std::map<std::string, std::string> valuesOf(const diagnostic_msgs::DiagnosticStatus& status)
{
  std::map<std::string, std::string> values;
  for (const auto& kv : status.values)
    values[kv.key] = kv.value;
  return values;
}

/// Calls a service, failing the test (false) if the call itself fails. A call whose connection
/// fails is tried once more after a second: on a loaded 2-core machine a connection to the
/// node's service port has been seen to fail once in a while although the node was serving.
template <class Srv>
bool call(const std::string& name, Srv& srv)
{
  if (ros::service::call(name, srv))
    return true;
  ros::Duration(1.0).sleep();
  if (!ros::service::call(name, srv))
  {
    ADD_FAILURE() << "service call " << name << " failed twice";
    return false;
  }
  return true;
}

/// The place holding `frame` as a member in a map message, or -1.
inline int placeOfFrame(const omni_topo_slam::TopologicalMap& map, omni_topo_slam::FrameIndex frame)
{
  for (const auto& place : map.places)
    for (const auto member : place.members)
      if (member == frame)
        return place.id;
  return -1;
}

/// Every frame index of a map message, ascending.
inline std::vector<omni_topo_slam::FrameIndex> framesOf(const omni_topo_slam::TopologicalMap& map)
{
  std::vector<omni_topo_slam::FrameIndex> frames;
  for (const auto& place : map.places)
    frames.insert(frames.end(), place.members.begin(), place.members.end());
  std::sort(frames.begin(), frames.end());
  return frames;
}

}  // namespace omni_topo_slam_test
