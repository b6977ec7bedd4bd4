#include "omni_topo_slam/ros/topo_slam_ros.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <system_error>

#include <dynamic_reconfigure/server.h>
#include <visualization_msgs/MarkerArray.h>

#include "omni_topo_slam/TopoSlamConfig.h"
#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/route.h"
#include "omni_topo_slam/ros/map_files.h"
#include "omni_topo_slam/ros/param_loader.h"
#include "omni_topo_slam/ros/visualization.h"

namespace omni_topo_slam_ros
{
namespace fs = std::filesystem;
using omni_topo_slam::concat;

namespace
{
/// Seconds between two repetitions of the same throttled warning.
constexpr double kWarnPeriod = 5.0;
/// Seconds without an image before the node warns, naming the topic.
constexpr double kNoImageTimeout = 5.0;
/// Seconds without an image before the node asks the master what the input topic carries.
constexpr double kInputCheckAfter = 2.0;
/// Least seconds between two map publications when the place did not change.
constexpr double kMapPeriod = 0.5;
/// Seconds between diagnostics.
constexpr double kDiagnosticsPeriod = 1.0;
/// Frames in the latency / processing-time figures.
constexpr std::size_t kFigureWindow = 50;
/// Transport queue of the image subscription: the callback only converts, so a few suffice.
constexpr std::uint32_t kSubscriberQueue = 10;
/// Places ranked by ~query_place when the request says 0.
constexpr std::size_t kDefaultQueryResults = 5;
/// Places ranked per frame in localisation mode (the best one is published).
constexpr std::size_t kLocalizationRanked = 3;
/// Poll step while waiting for a transform (s).
constexpr double kTfPollStep = 0.005;

double msBetween(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}

void pushFigure(std::deque<double>& window, double value)
{
  window.push_back(value);
  if (window.size() > kFigureWindow)
    window.pop_front();
}

double mean(const std::deque<double>& values)
{
  return values.empty() ? 0.0 : std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

/// Why `path` cannot be a map file for the services, or "" if it may be.
std::string pathProblem(const std::string& path, bool must_exist)
{
  if (path.empty())
    return "empty path";
  std::error_code ec;
  if (fs::is_directory(path, ec))
    return concat("'", path, "' is a directory, not a map file");
  if (must_exist && !fs::exists(path, ec))
    return concat("'", path, "' does not exist");
  return "";
}

/// Bytes of a database and its write-ahead log (0 for "" or a missing file).
double databaseBytes(const std::string& path)
{
  if (path.empty())
    return 0.0;
  double bytes = 0.0;
  for (const std::string& file : { path, path + "-wal" })
  {
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (!ec)
      bytes += static_cast<double>(size);
  }
  return bytes;
}

/// This process's resident memory (VmRSS of /proc/self/status), bytes; 0 if unknown.
double residentBytes()
{
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.compare(0, 6, "VmRSS:") == 0)
      return std::atof(line.c_str() + 6) * 1024.0;  // "VmRSS:   123456 kB"
  return 0.0;
}

/// The place a request names: by label when it is not empty, else by id; nullopt and `error`
/// when there is no such place or the label names several.
std::optional<omni_topo_slam::PlaceId> placeOf(const omni_topo_slam::MapSnapshot& map, int id, const std::string& label,
                                               std::string& error)
{
  if (!label.empty())
  {
    const std::vector<omni_topo_slam::PlaceId> ids = omni_topo_slam::placesLabelled(map, label);
    if (ids.size() == 1)
      return ids.front();
    if (ids.empty())
    {
      error = concat("no place is labelled '", label, "' (~set_label names places)");
      return std::nullopt;
    }
    std::string list;
    for (const auto p : ids)
      list += (list.empty() ? "" : ", ") + concat(p);
    error = concat("the label '", label, "' names places ", list, ": give an id");
    return std::nullopt;
  }
  if (!map.findPlace(id))
  {
    error = concat("no place ", id, " (the map has ", map.nodes.size(), " places)");
    return std::nullopt;
  }
  return id;
}

/// Points the core's log at rosconsole (named logger "ros.omni_topo_slam.core").
void routeCoreLogToRosconsole()
{
  omni_topo_slam::setLogSink([](omni_topo_slam::LogLevel level, const std::string& message) {
    switch (level)
    {
      case omni_topo_slam::LogLevel::Debug:
        ROS_DEBUG_NAMED("core", "%s", message.c_str());
        break;
      case omni_topo_slam::LogLevel::Info:
        ROS_INFO_NAMED("core", "%s", message.c_str());
        break;
      case omni_topo_slam::LogLevel::Warn:
        ROS_WARN_NAMED("core", "%s", message.c_str());
        break;
      case omni_topo_slam::LogLevel::Error:
        ROS_ERROR_NAMED("core", "%s", message.c_str());
        break;
    }
  });
}

/// The live parameters of a dynamic_reconfigure config (cfg/TopoSlam.cfg) written over `target`.
void applyConfig(const omni_topo_slam::TopoSlamConfig& config, NodeConfig& target)
{
  auto& m = target.params.map;
  m.join_threshold = config.map_join_threshold;
  m.recompute_threshold = config.map_recompute_threshold;
  m.loop_consistency = config.map_loop_consistency;
  m.jump_margin = config.map_jump_margin;
  m.loop_min_coverage = config.map_loop_min_coverage;
  m.member_anchor = config.map_member_anchor;
  m.established_gap = config.map_established_gap;
  target.params.runtime.process_every_n = config.process_every_n;
  target.node.max_rate_hz = config.max_rate_hz;
}

/// The dynamic_reconfigure config of the live parameters in `source`.
omni_topo_slam::TopoSlamConfig configOf(const NodeConfig& source)
{
  omni_topo_slam::TopoSlamConfig config = omni_topo_slam::TopoSlamConfig::__getDefault__();
  const auto& m = source.params.map;
  config.map_join_threshold = m.join_threshold;
  config.map_recompute_threshold = m.recompute_threshold;
  config.map_loop_consistency = m.loop_consistency;
  config.map_jump_margin = m.jump_margin;
  config.map_loop_min_coverage = m.loop_min_coverage;
  config.map_member_anchor = m.member_anchor;
  config.map_established_gap = m.established_gap;
  config.process_every_n = source.params.runtime.process_every_n;
  config.max_rate_hz = source.node.max_rate_hz;
  return config;
}

/// Every parameter of a registry (Params or NodeParams) as "key" and text, in order.
template <class R>
std::vector<std::pair<std::string, std::string>> textsOf(const R& registry)
{
  std::vector<std::pair<std::string, std::string>> texts;
  visitParams(registry, [&](const omni_topo_slam::ParamInfo& info, const auto& value) {
    texts.emplace_back(info.key, omni_topo_slam::paramToString(value));
  });
  return texts;
}

/// "key old -> new" for every parameter whose text differs, joined by ", " ("" if none).
std::string changedParams(const NodeConfig& before, const NodeConfig& after)
{
  auto old_values = textsOf(before.params);
  auto new_values = textsOf(after.params);
  for (auto& entry : textsOf(before.node))
    old_values.push_back(std::move(entry));
  for (auto& entry : textsOf(after.node))
    new_values.push_back(std::move(entry));
  std::string changes;
  for (std::size_t i = 0; i < new_values.size(); ++i)
    if (new_values[i].second != old_values[i].second)
      changes += concat(changes.empty() ? "" : ", ", new_values[i].first, " ", old_values[i].second, " -> ",
                        new_values[i].second);
  return changes;
}

/// The resolved name of the input topic for the chosen transport.
std::string inputTopic(const ros::NodeHandle& nh, const NodeParams& node)
{
  const std::string base = nh.resolveName("image");
  return node.image_transport == "compressed" ? base + "/compressed" : base;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Set-up and shutdown
// ---------------------------------------------------------------------------------------------

TopoSlamRos::TopoSlamRos(ros::NodeHandle nh, ros::NodeHandle pnh)
  : nh_(nh)
  , pnh_(pnh)
  , config_(loadParams(pnh))
  , map_folder_(expandPath(config_.node.map_folder))
  , image_topic_(inputTopic(nh, config_.node))
  , rate_throttle_(config_.node.max_rate_hz)
  , diagnostics_min_rate_(config_.node.diagnostics_min_rate_hz)
  , diagnostics_max_rate_(config_.node.diagnostics_max_rate_hz > 0.0 ? config_.node.diagnostics_max_rate_hz
                                                                     : std::numeric_limits<double>::infinity())
  , input_rate_(diagnostic_updater::FrequencyStatusParam(&diagnostics_min_rate_, &diagnostics_max_rate_), "input rate")
  , frame_delay_(diagnostic_updater::TimeStampStatusParam(-1.0, config_.node.diagnostics_max_delay), "frame delay")
  , queue_(static_cast<std::size_t>(config_.node.queue_size))
  , warnings_(kWarnPeriod)
  , it_(nh)
  , diagnostics_(nh, pnh, pnh.getNamespace())
{
  routeCoreLogToRosconsole();
  try
  {
    validate(config_);
  }
  catch (const std::invalid_argument& e)
  {
    ROS_FATAL("%s: invalid configuration: %s", pnh_.getNamespace().c_str(), e.what());
    throw;
  }
  localizing_ = config_.params.runtime.mode == "localization";
  openSession();

  if (!config_.node.map_frame.empty())
  {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh_);
  }
  if (!config_.node.place_frame.empty())
    place_broadcaster_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
  advertise();
  last_image_time_ = Clock::now();
  worker_ = std::thread(&TopoSlamRos::workerLoop, this);
  publishMap();
  if (localizing_)
    ROS_INFO(
        "%s: mode localization: each frame is recognised on the map of '%s' (%zu places); nothing is added "
        "to the map or the database (~set_mode mapping extends it)",
        pnh_.getNamespace().c_str(), session_->databasePath().c_str(), session_->map().numPlaces());
  ROS_INFO("%s: listening on %s (%s); %s", pnh_.getNamespace().c_str(), image_topic_.c_str(),
           config_.node.image_transport.c_str(),
           session_->hasDatabase() ? concat("map database '", session_->databasePath(), "'",
                                            session_->databaseReadOnly() ? " (read-only)" : "")
                                         .c_str()
                                   : "no database (map in memory only)");
}

TopoSlamRos::~TopoSlamRos()
{
  stopping_ = true;
  // No callback may start once the members it uses begin to go away.
  image_sub_.shutdown();
  compressed_sub_.shutdown();
  for (auto& service : services_)
    service.shutdown();
  if (reconfigure_)
  {
    reconfigure_->clearCallback();  // waits for a change being applied
    reconfigure_.reset();
  }
  map_timer_.stop();
  diagnostics_timer_.stop();
  // The worker finishes (commits, publishes) the frame in flight; waiting frames are discarded.
  queue_.close();
  if (worker_.joinable())
    worker_.join();
  std::lock_guard<std::mutex> lock(map_mutex_);
  const std::string path = session_->databasePath();
  const omni_topo_slam::SessionClose closed = session_->close();
  if (!closed.had_database)
    return;
  // After ros::shutdown() (the node's signal path) rosconsole prints nothing any more.
  const auto error = [this](const std::string& message) {
    ROS_ERROR("%s: %s", pnh_.getNamespace().c_str(), message.c_str());
    if (ros::isShuttingDown())
      std::cerr << pnh_.getNamespace() << ": " << message << std::endl;
  };
  if (closed.caught_up_frames > 0)
    ROS_INFO("%s: stored the %ld frames the database '%s' lacked", pnh_.getNamespace().c_str(),
             static_cast<long>(closed.caught_up_frames), path.c_str());
  if (!closed.catch_up_error.empty())
    error(closed.catch_up_error);
  if (closed.close_error.empty())
    ROS_INFO("%s: closed database '%s'", pnh_.getNamespace().c_str(), path.c_str());
  else
    error(closed.close_error);
}

void TopoSlamRos::openSession()
{
  omni_topo_slam::SessionOptions options;
  options.database = expandPath(config_.params.runtime.database);
  options.read_only = config_.params.runtime.read_only;
  options.localization = localizing_;
  options.database_max_mb = config_.params.runtime.database_max_mb;
  options.session_stamp = ros::WallTime::now().toSec();
  const std::string& path = options.database;
  if (path.empty())
  {
    ROS_WARN(
        "%s: no database (~database is empty): the map is kept in memory only and lost when the node "
        "stops; ~save_map saves it",
        pnh_.getNamespace().c_str());
    session_ = std::make_unique<omni_topo_slam::MapSession>(config_.params, options);
    return;
  }
  try
  {
    std::error_code ec;
    if (config_.params.runtime.new_map && (options.read_only || options.localization))
      throw std::runtime_error("new_map and read_only are both set: a new map needs a database to write");
    if (config_.params.runtime.new_map && fs::exists(path, ec))
    {
      const std::string aside = setDatabaseAside(path, std::time(nullptr));
      ROS_INFO("%s: new_map: moved the old database '%s' aside to '%s'", pnh_.getNamespace().c_str(), path.c_str(),
               aside.c_str());
    }
    session_ = std::make_unique<omni_topo_slam::MapSession>(config_.params, options);
    continueFrameIndices();
    if (session_->continued())
      ROS_INFO("%s: continuing the map of '%s': %zu places, %zu frames", pnh_.getNamespace().c_str(), path.c_str(),
               session_->map().numPlaces(), session_->map().numFrames());
    else
      ROS_INFO("%s: created the database '%s'", pnh_.getNamespace().c_str(), path.c_str());
  }
  catch (const std::exception& e)
  {
    session_.reset();
    const std::string message = concat("cannot use database '", path, "': ", e.what());
    ROS_FATAL("%s: %s", pnh_.getNamespace().c_str(), message.c_str());
    throw std::runtime_error(message);
  }
}

void TopoSlamRos::advertise()
{
  place_pub_ = pnh_.advertise<omni_topo_slam::PlaceEvent>("place", 100);
  map_pub_ = pnh_.advertise<omni_topo_slam::TopologicalMap>("map", 1, true);
  // A new rviz gets the markers at the next timer tick, not only after the next change.
  markers_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>(
      "markers", 1, [this](const ros::SingleSubscriberPublisher&) { map_dirty_ = true; });
  debug_pub_ = image_transport::ImageTransport(pnh_).advertise("debug_image", 1);

  services_.push_back(pnh_.advertiseService("get_current_place", &TopoSlamRos::getCurrentPlace, this));
  services_.push_back(pnh_.advertiseService("query_place", &TopoSlamRos::queryPlace, this));
  services_.push_back(pnh_.advertiseService("get_map", &TopoSlamRos::getMap, this));
  services_.push_back(pnh_.advertiseService("save_map", &TopoSlamRos::saveMap, this));
  services_.push_back(pnh_.advertiseService("load_map", &TopoSlamRos::loadMap, this));
  services_.push_back(pnh_.advertiseService("merge_map", &TopoSlamRos::mergeMap, this));
  services_.push_back(pnh_.advertiseService("set_label", &TopoSlamRos::setLabel, this));
  services_.push_back(pnh_.advertiseService("get_place_image", &TopoSlamRos::getPlaceImage, this));
  services_.push_back(pnh_.advertiseService("get_route", &TopoSlamRos::getRoute, this));
  services_.push_back(pnh_.advertiseService("set_mode", &TopoSlamRos::setMode, this));
  services_.push_back(pnh_.advertiseService("reset", &TopoSlamRos::reset, this));
  services_.push_back(pnh_.advertiseService("pause", &TopoSlamRos::pause, this));
  services_.push_back(pnh_.advertiseService("resume", &TopoSlamRos::resume, this));
  // dynamic_reconfigure (~set_parameters, ~parameter_descriptions, ~parameter_updates), started
  // from the values loaded above, so that dynparam get and rqt_reconfigure show the node's own.
  reconfigure_ =
      std::make_unique<dynamic_reconfigure::Server<omni_topo_slam::TopoSlamConfig>>(reconfigure_mutex_, pnh_);
  reconfigure_->updateConfig(configOf(config_));
  reconfigure_->setCallback(
      [this](omni_topo_slam::TopoSlamConfig& config, std::uint32_t level) { reconfigure(config, level); });

  diagnostics_.setHardwareID("none");
  diagnostics_.add("topological SLAM", this, &TopoSlamRos::diagnose);
  map_timer_ = nh_.createSteadyTimer(ros::WallDuration(kMapPeriod), &TopoSlamRos::mapTimer, this);
  diagnostics_timer_ =
      nh_.createSteadyTimer(ros::WallDuration(kDiagnosticsPeriod), &TopoSlamRos::diagnosticsTimer, this);

  if (config_.node.image_transport == "compressed")
    compressed_sub_ = nh_.subscribe(image_topic_, kSubscriberQueue, &TopoSlamRos::compressedCallback, this);
  else
    image_sub_ = it_.subscribe("image", kSubscriberQueue, &TopoSlamRos::imageCallback, this,
                               image_transport::TransportHints("raw"));
}

// ---------------------------------------------------------------------------------------------
// Input
// ---------------------------------------------------------------------------------------------

void TopoSlamRos::imageCallback(const sensor_msgs::ImageConstPtr& msg)
{
  if (const auto frame = admit(msg->header))
    handOver(imageToCv(*msg), msg->header, *frame);
}

void TopoSlamRos::compressedCallback(const sensor_msgs::CompressedImageConstPtr& msg)
{
  if (const auto frame = admit(msg->header))
    handOver(compressedToCv(*msg), msg->header, *frame);
}

std::optional<TopoSlamRos::FrameIndex> TopoSlamRos::admit(const std_msgs::Header& header)
{
  const FrameIndex frame = next_frame_++;
  ++received_;
  input_rate_.tick();
  const double stamp = header.stamp.toSec();
  bool backwards = false;
  double previous = 0.0;
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    last_image_time_ = Clock::now();
    backwards = stamp < last_stamp_;
    previous = last_stamp_;
    last_stamp_ = stamp;
  }
  if (backwards)
  {
    // A looped bag: the stream restarts in time. Old transforms would only mislead lookups.
    warnThrottled(false, "stamps backwards",
                  concat("stamps went backwards on ", image_topic_, " (", std::fixed, std::setprecision(3), stamp,
                         " s after ", previous, " s at frame ", frame,
                         "): a looped bag? Processing continues; frame indices keep counting"));
    if (tf_buffer_)
      tf_buffer_->clear();
  }
  if (paused_)
    return std::nullopt;
  {
    // Under the lock: dynamic_reconfigure changes both (reconfigure()).
    std::lock_guard<std::mutex> lock(input_mutex_);
    if (frame % config_.params.runtime.process_every_n != 0 || !rate_throttle_.admit(stamp))
      return std::nullopt;
  }
  return frame;
}

void TopoSlamRos::handOver(ImageConversion converted, const std_msgs::Header& header, FrameIndex frame)
{
  if (!converted.ok())
  {
    reject(frame, converted.error);
    return;
  }
  QueuedFrame queued;
  queued.input.image = std::move(converted.image);
  queued.input.stamp = header.stamp.toSec();
  queued.input.frame = frame;
  queued.header = header;
  queued.received = Clock::now();
  queued.generation = generation_;
  if (queue_.push(std::move(queued)))
  {
    const auto dropped = ++dropped_;
    warnThrottled(false, "queue full",
                  concat("processing queue full (", queue_.capacity(), " frames): dropped the oldest waiting frame (",
                         dropped,
                         " dropped so far); the input is faster than the pipeline, consider ~process_every_n"));
  }
}

void TopoSlamRos::reject(FrameIndex frame, const std::string& why)
{
  const auto rejected = ++rejected_;
  warnThrottled(false, "reject: " + LogThrottle::kindOf(why),
                concat("frame ", frame, " on ", image_topic_, " rejected, map unchanged: ", why, " (", rejected,
                       " rejected so far)"));
}

void TopoSlamRos::warnThrottled(bool error, const std::string& kind, const std::string& message)
{
  std::int64_t suppressed = 0;
  if (!warnings_.allow(kind, suppressed))
    return;
  const std::string text =
      suppressed > 0 ? concat(message, " [", suppressed, " more like it in the last ", kWarnPeriod, " s]") : message;
  if (error)
    ROS_ERROR("%s: %s", pnh_.getNamespace().c_str(), text.c_str());
  else
    ROS_WARN("%s: %s", pnh_.getNamespace().c_str(), text.c_str());
}

// ---------------------------------------------------------------------------------------------
// Worker
// ---------------------------------------------------------------------------------------------

void TopoSlamRos::workerLoop()
{
  while (auto frame = queue_.pop())
    processFrame(std::move(*frame));
}

std::optional<omni_topo_slam::Pose2D> TopoSlamRos::lookupPose(const ros::Time& stamp, FrameIndex frame)
{
  if (!tf_buffer_)
    return std::nullopt;
  const auto& rt = config_.node;
  // Wait in wall time: with a paused simulated clock a ROS-time timeout would never expire.
  const auto deadline = Clock::now() + std::chrono::duration<double>(rt.tf_timeout);
  std::string error;
  while (!stopping_)
  {
    if (tf_buffer_->canTransform(rt.map_frame, rt.base_frame, stamp, &error))
    {
      try
      {
        return poseFromTransform(tf_buffer_->lookupTransform(rt.map_frame, rt.base_frame, stamp).transform);
      }
      catch (const tf2::TransformException& e)
      {
        error = e.what();
        break;
      }
    }
    if (Clock::now() >= deadline)
      break;
    std::this_thread::sleep_for(std::chrono::duration<double>(kTfPollStep));
  }
  warnThrottled(false, "tf: " + LogThrottle::kindOf(error),
                concat("no pose for frame ", frame, " (", rt.map_frame, " -> ", rt.base_frame, " at ", std::fixed,
                       std::setprecision(3), stamp.toSec(), " s), its pose stays unknown: ", error));
  return std::nullopt;
}

void TopoSlamRos::localizeFrame(const QueuedFrame& frame)
{
  const auto start = Clock::now();
  omni_topo_slam::QueryResult query;
  omni_topo_slam::PlaceEvent event;
  bool place_changed = false;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    if (frame.generation != generation_)
      return;  // queued before a load replaced the map
    query = session_->pipeline().query(frame.input.image, kLocalizationRanked);
    if (query.ok)
    {
      event = localizationToMsg(query, config_.params.map.join_threshold, frame.header, frame.input.frame,
                                msBetween(start, Clock::now()), rejected_, dropped_);
      place_changed = event.place != localized_place_;
      localized_place_ = event.place;
      localized_similarity_ = event.similarity;
    }
  }
  if (!query.ok)
  {
    reject(frame.input.frame, concat("cannot localise: ", query.error));
    return;
  }
  ++processed_;
  frame_delay_.tick(frame.header.stamp);
  if (!ros::ok())
    return;
  place_pub_.publish(event);
  // The markers and ~place_frame follow the recognised place.
  if (place_changed)
    publishMap();
  std::lock_guard<std::mutex> lock(figures_mutex_);
  pushFigure(latency_ms_, msBetween(frame.received, Clock::now()));
  pushFigure(processing_ms_, event.total_ms);
}

omni_topo_slam::PlaceId TopoSlamRos::currentPlace() const
{
  return localizing_ ? localized_place_ : session_->map().currentPlace();
}

void TopoSlamRos::processFrame(QueuedFrame frame)
{
  if (localizing_)
  {
    localizeFrame(frame);
    return;
  }
  frame.input.pose = lookupPose(frame.header.stamp, frame.input.frame);
  // Encoded outside the lock; stored if the frame becomes a kept member.
  std::vector<unsigned char> thumbnail = thumbnailJpeg(frame.input.image, config_.params.runtime.thumbnail_width);
  const bool want_debug = debug_pub_.getNumSubscribers() > 0;
  omni_topo_slam::SessionFrame processed;
  omni_topo_slam::FrameDetails details;
  std::string database;  ///< the database's path, named when it takes writes again
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    if (frame.generation != generation_)
      return;  // queued before a load replaced the map
    session_->setKeepDetails(want_debug);
    processed = session_->process(frame.input, std::move(thumbnail));
    if (processed.result.accepted)
    {
      ++map_version_;
      if (want_debug)
        details = session_->pipeline().lastDetails();
    }
    if (processed.recovered_frames > 0)
      database = session_->databasePath();
  }
  const omni_topo_slam::FrameResult& result = processed.result;
  if (!processed.write_error.empty())
    warnThrottled(true, "database write",
                  concat("frame ", result.record.frame, " is not stored: ", processed.write_error,
                         ". Mapping continues in memory (", processed.unsaved_frames,
                         " frames not stored, since frame ", processed.first_unsaved,
                         "); every frame retries the database; ~save_map to another path saves the whole map"));
  if (processed.recovered_frames > 0)
    ROS_INFO("%s: the database '%s' takes writes again: stored the %ld frames since frame %ld",
             pnh_.getNamespace().c_str(), database.c_str(), static_cast<long>(processed.recovered_frames),
             static_cast<long>(processed.recovered_since));
  if (!result.accepted)
  {
    reject(frame.input.frame, result.error);
    return;
  }
  ++processed_;
  frame_delay_.tick(frame.header.stamp);
  // After ros::shutdown() (a signal) the frame is committed; its publishers are gone.
  if (!ros::ok())
    return;
  place_pub_.publish(eventToMsg(result, frame.header, rejected_, dropped_, processed.unsaved_frames));

  const auto& d = result.decision;
  const bool place_changed = d.new_place || d.loop_closure || !d.representative_changes.empty();
  bool due = place_changed;
  {
    std::lock_guard<std::mutex> lock(publish_mutex_);
    due = due || msBetween(last_map_publish_, Clock::now()) >= kMapPeriod * 1e3;
  }
  if (due)
    publishMap();
  else
    map_dirty_ = true;

  if (want_debug)
  {
    const cv::Mat canvas = drawDebugImage(details, result);
    if (!canvas.empty())
      debug_pub_.publish(imageFromCv(canvas, frame.header));
  }
  std::lock_guard<std::mutex> lock(figures_mutex_);
  pushFigure(latency_ms_, msBetween(frame.received, Clock::now()));
  pushFigure(processing_ms_, result.times.total());
}

std::string TopoSlamRos::serviceMapPath(const std::string& requested, bool must_exist, std::string& problem) const
{
  const std::string path = resolveMapPath(requested, map_folder_, config_.node.allow_any_path, problem);
  if (problem.empty())
    problem = pathProblem(path, must_exist);
  return path;
}

void TopoSlamRos::mapReplaced()
{
  ++generation_;  // frames queued for the map before are dropped
  ++map_version_;
  continueFrameIndices();
  map_dirty_ = true;
}

void TopoSlamRos::continueFrameIndices()
{
  const FrameIndex after_map = session_->nextFrameIndex();
  FrameIndex current = next_frame_;
  while (current < after_map && !next_frame_.compare_exchange_weak(current, after_map))
  {
  }
}

// ---------------------------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------------------------

omni_topo_slam::TopologicalMap TopoSlamRos::mapMsg(const omni_topo_slam::MapSnapshot& snapshot,
                                                   omni_topo_slam::PlaceId current) const
{
  std_msgs::Header header;
  header.frame_id = config_.node.map_frame;
  if (!snapshot.frames.empty())
    header.stamp = timeToMsg(snapshot.frames.back().stamp);
  return mapToMsg(snapshot, current, header);
}

void TopoSlamRos::publishMap()
{
  omni_topo_slam::TopologicalMap msg;
  std::uint64_t version = 0;
  visualization_msgs::MarkerArray markers;
  geometry_msgs::TransformStamped place_tf;
  const bool want_markers = markers_pub_.getNumSubscribers() > 0;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    const omni_topo_slam::MapSnapshot snapshot = session_->pipeline().snapshot();
    const omni_topo_slam::PlaceId current = currentPlace();
    msg = mapMsg(snapshot, current);
    version = map_version_;
    if (place_broadcaster_)
      place_tf = placeTransform(snapshot, current, config_.node.map_frame, config_.node.place_frame, ros::Time::now());
    if (want_markers)
    {
      // Stamp 0: rviz draws the markers with the latest transform of their frame.
      std_msgs::Header header = msg.header;
      header.stamp = ros::Time();
      markers = mapToMarkers(snapshot, current, header);
    }
  }
  std::lock_guard<std::mutex> lock(publish_mutex_);
  // Two threads may publish: never replace a newer map by an older one.
  if (version < published_version_)
    return;
  published_version_ = version;
  last_map_publish_ = Clock::now();
  map_pub_.publish(msg);
  if (want_markers)
    markers_pub_.publish(markers);
  // Latched: an rviz started later finds the frame, and so does one without any other tf.
  if (place_broadcaster_ && (!sent_place_ || sent_place_->translation.x != place_tf.transform.translation.x ||
                             sent_place_->translation.y != place_tf.transform.translation.y ||
                             sent_place_->rotation.z != place_tf.transform.rotation.z))
  {
    place_broadcaster_->sendTransform(place_tf);
    sent_place_ = place_tf.transform;
  }
}

void TopoSlamRos::mapTimer(const ros::SteadyTimerEvent&)
{
  if (map_dirty_.exchange(false))
    publishMap();
}

// ---------------------------------------------------------------------------------------------
// Services
// ---------------------------------------------------------------------------------------------

bool TopoSlamRos::getCurrentPlace(omni_topo_slam::GetCurrentPlace::Request&,
                                  omni_topo_slam::GetCurrentPlace::Response& res)
{
  std::lock_guard<std::mutex> lock(map_mutex_);
  const auto& map = session_->map();
  if (localizing_ && localized_place_ == omni_topo_slam::kNoPlace)
  {
    res.success = false;
    res.place = omni_topo_slam::kNoPlace;
    res.similarity = localized_similarity_;
    res.message = concat("unknown: the last frame matched no place at map_join_threshold ",
                         config_.params.map.join_threshold, " (mode localization)");
    return true;
  }
  const omni_topo_slam::PlaceNode* place = map.place(currentPlace());
  if (!place || (map.frames().empty() && !localizing_))
  {
    res.success = false;
    res.message = map.numPlaces() == 0 ? "no frame has been processed yet"
                                       : "no current place (a new session has not processed a frame yet)";
    res.place = omni_topo_slam::kNoPlace;
    return true;
  }
  const auto& record = place->record;
  res.success = true;
  res.place = record.id;
  res.representative = record.representative;
  res.similarity = localizing_ ? localized_similarity_ : map.frames().back().similarity;
  res.member_count = static_cast<std::int32_t>(record.members.size());
  res.has_pose = record.pose.has_value();
  if (record.pose)
    res.pose = poseToMsg(*record.pose);
  else
    res.pose.orientation.w = 1.0;
  res.label = record.label;
  return true;
}

bool TopoSlamRos::queryPlace(omni_topo_slam::QueryPlace::Request& req, omni_topo_slam::QueryPlace::Response& res)
{
  res.best_place = omni_topo_slam::kNoPlace;
  if (req.max_results < 0)
  {
    res.success = false;
    res.message = concat("max_results = ", req.max_results, " must be >= 0 (0 = ", kDefaultQueryResults, ")");
    return true;
  }
  ImageConversion converted = imageToCv(req.image);
  if (!converted.ok())
  {
    res.success = false;
    res.message = concat("query image: ", converted.error);
    return true;
  }
  const std::size_t max_results =
      req.max_results == 0 ? kDefaultQueryResults : static_cast<std::size_t>(req.max_results);
  std::lock_guard<std::mutex> lock(map_mutex_);
  queryToMsg(session_->pipeline().query(converted.image, max_results), config_.params.map.join_threshold, res);
  return true;
}

bool TopoSlamRos::getMap(omni_topo_slam::GetMap::Request&, omni_topo_slam::GetMap::Response& res)
{
  std::lock_guard<std::mutex> lock(map_mutex_);
  res.map = mapMsg(session_->pipeline().snapshot(), currentPlace());
  res.database = session_->databasePath();
  res.read_only = session_->hasDatabase() ? session_->databaseReadOnly() : session_->sourceReadOnly();
  res.source = session_->source();
  return true;
}

bool TopoSlamRos::saveMap(omni_topo_slam::SaveMap::Request& req, omni_topo_slam::SaveMap::Response& res)
{
  res.success = false;
  std::string problem;
  const std::string path = serviceMapPath(req.path, false, problem);
  if (!problem.empty())
  {
    res.message = problem;
    return true;
  }
  std::lock_guard<std::mutex> lock(map_mutex_);
  std::error_code ec;
  if (fs::path(path).parent_path() == fs::path(map_folder_) && !fs::exists(map_folder_, ec))
    fs::create_directories(map_folder_, ec);
  try
  {
    session_->save(path);
    res.success = true;
    res.message = concat("saved ", session_->map().numPlaces(), " places and ", session_->map().numFrames(),
                         " frames to '", path, "'");
    ROS_INFO("%s: %s", pnh_.getNamespace().c_str(), res.message.c_str());
  }
  catch (const std::exception& e)
  {
    res.message = e.what();
  }
  return true;
}

bool TopoSlamRos::loadMap(omni_topo_slam::LoadMap::Request& req, omni_topo_slam::LoadMap::Response& res)
{
  res.success = false;
  std::lock_guard<std::mutex> lock(map_mutex_);
  res.places = static_cast<std::int32_t>(session_->map().numPlaces());
  std::string problem;
  const std::string path = serviceMapPath(req.path, true, problem);
  if (!problem.empty())
  {
    res.message = problem + " (the map in memory is kept)";
    return true;
  }
  if (session_->isDatabase(path))
  {
    res.success = true;
    res.message = concat("'", path, "' is the live database: the map in memory is its content");
    return true;
  }
  omni_topo_slam::SessionLoad loaded;
  try
  {
    loaded = session_->load(path, req.read_only || config_.params.runtime.read_only, ros::WallTime::now().toSec());
  }
  catch (const std::exception& e)
  {
    res.message = concat(e.what(), " (the map in memory is kept)");
    return true;
  }
  for (const std::string& warning : loaded.warnings)
    ROS_WARN("%s: %s", pnh_.getNamespace().c_str(), warning.c_str());
  mapReplaced();
  res.success = true;
  res.places = static_cast<std::int32_t>(session_->map().numPlaces());
  res.message = concat("loaded ", res.places, " places and ", session_->map().numFrames(), " frames from '", path, "'",
                       loaded.continues ? " (mapping continues into it)" : " (read-only)",
                       loaded.detached.empty() ? std::string()
                                               : concat("; database '", loaded.detached, "' is no longer written"));
  ROS_INFO("%s: %s", pnh_.getNamespace().c_str(), res.message.c_str());
  return true;
}

bool TopoSlamRos::mergeMap(omni_topo_slam::MergeMap::Request& req, omni_topo_slam::MergeMap::Response& res)
{
  res.success = false;
  std::lock_guard<std::mutex> lock(map_mutex_);
  res.places = static_cast<std::int32_t>(session_->map().numPlaces());
  std::string problem;
  const std::string path = serviceMapPath(req.path, true, problem);
  if (!problem.empty())
  {
    res.message = problem + " (the map is kept)";
    return true;
  }
  omni_topo_slam::MergeReport report;
  try
  {
    report = session_->merge(path, req.robot, ros::WallTime::now().toSec());
  }
  catch (const std::exception& e)
  {
    res.message = concat(e.what(), " (the map is kept)");
    return true;
  }
  mapReplaced();
  res.success = true;
  res.places_joined = report.places_joined;
  res.places_added = report.places_added;
  res.sessions_added = report.sessions_added;
  res.places = static_cast<std::int32_t>(session_->map().numPlaces());
  res.message = concat("merged '", path, "': ", report.summary(), "; the map has ", res.places, " places and ",
                       session_->map().numFrames(), " frames");
  ROS_INFO("%s: %s", pnh_.getNamespace().c_str(), res.message.c_str());
  return true;
}

bool TopoSlamRos::setLabel(omni_topo_slam::SetLabel::Request& req, omni_topo_slam::SetLabel::Response& res)
{
  if (const std::string problem = labelProblem(req.label); !problem.empty())
  {
    res.success = false;
    res.message = problem + " (nothing changed)";
    return true;
  }
  std::lock_guard<std::mutex> lock(map_mutex_);
  std::string error;
  if (!session_->setLabel(req.place, req.label, error))
  {
    res.success = false;
    res.message = concat("no place ", req.place, " (the map has ", session_->map().numPlaces(), " places)");
    return true;
  }
  ++map_version_;
  map_dirty_ = true;
  res.success = error.empty();
  res.message = error.empty() ? concat("place ", req.place, " labelled '", req.label, "'",
                                       session_->databaseReadOnly() ? " (in memory only: read-only database)" : "")
                              : concat("label set in memory, but ", error);
  return true;
}

bool TopoSlamRos::getPlaceImage(omni_topo_slam::GetPlaceImage::Request& req,
                                omni_topo_slam::GetPlaceImage::Response& res)
{
  res.success = false;
  res.place = omni_topo_slam::kNoPlace;
  std::lock_guard<std::mutex> lock(map_mutex_);
  const omni_topo_slam::MapSnapshot snapshot = session_->pipeline().snapshot();
  std::string error;
  const std::optional<omni_topo_slam::PlaceId> id = placeOf(snapshot, req.place, req.label, error);
  if (!id)
  {
    res.message = error;
    return true;
  }
  const omni_topo_slam::PlaceRecord& place = *snapshot.findPlace(*id);
  res.place = place.id;
  res.representative = place.representative;
  res.label = place.label;
  std::optional<std::vector<unsigned char>> jpeg;
  try
  {
    jpeg = session_->thumbnail(place.representative);
  }
  catch (const std::exception& e)
  {
    res.message = concat("cannot read the picture of place ", place.id, ": ", e.what());
    return true;
  }
  if (!jpeg)
  {
    res.message = concat("the map holds no picture of place ", place.id, " (representative frame ",
                         place.representative, "): it was mapped with ~thumbnail_width 0 or by an older version");
    return true;
  }
  res.image.format = "jpeg";
  res.image.data = std::move(*jpeg);
  for (const auto& f : snapshot.frames)
    if (f.frame == place.representative)
      res.image.header.stamp = timeToMsg(f.stamp);
  res.image.header.frame_id = config_.node.map_frame;
  res.success = true;
  return true;
}

bool TopoSlamRos::getRoute(omni_topo_slam::GetRoute::Request& req, omni_topo_slam::GetRoute::Response& res)
{
  res.success = false;
  res.length = std::numeric_limits<double>::quiet_NaN();
  std::lock_guard<std::mutex> lock(map_mutex_);
  const omni_topo_slam::MapSnapshot snapshot = session_->pipeline().snapshot();
  std::string error;
  const auto from = placeOf(snapshot, req.from_place, req.from_label, error);
  if (!from)
  {
    res.message = "start: " + error;
    return true;
  }
  const auto to = placeOf(snapshot, req.to_place, req.to_label, error);
  if (!to)
  {
    res.message = "goal: " + error;
    return true;
  }
  const std::optional<omni_topo_slam::Route> route = omni_topo_slam::shortestRoute(snapshot, *from, *to);
  if (!route)
  {
    res.message = concat("no route from place ", *from, " to place ", *to,
                         ": no chain of driven edges joins them (separate sessions never linked by a revisit?)");
    return true;
  }
  routeToMsg(*route, snapshot, res);
  res.success = true;
  res.message = concat(route->places.size(), " places from ", *from, " to ", *to);
  return true;
}

bool TopoSlamRos::setMode(omni_topo_slam::SetMode::Request& req, omni_topo_slam::SetMode::Response& res)
{
  std::lock_guard<std::mutex> lock(map_mutex_);
  res.success = false;
  const auto current = [this] { return std::string(localizing_ ? "localization" : "mapping"); };
  res.mode = current();
  if (req.mode != "mapping" && req.mode != "localization")
  {
    res.message = concat("unknown mode '", req.mode, "': mapping or localization");
    return true;
  }
  if (req.mode == res.mode)
  {
    res.success = true;
    res.message = concat("already in mode ", req.mode);
    return true;
  }
  if (req.mode == "localization")
  {
    if (session_->map().numPlaces() == 0)
    {
      res.message = "the map is empty: there is nothing to localise on (map first, or ~load_map)";
      return true;
    }
    localizing_ = true;
    localized_place_ = omni_topo_slam::kNoPlace;
    res.message = concat("mode localization on ", session_->map().numPlaces(),
                         " places: frames are recognised, nothing is added to the map or the database");
  }
  else
  {
    // Back to mapping: a database opened read-only for localisation is opened for writing, and
    // the robot may be anywhere now: no edge from the place mapped last.
    std::string warning;
    try
    {
      warning = session_->startMapping(ros::WallTime::now().toSec());
    }
    catch (const std::exception& e)
    {
      res.message = concat("cannot open the database for mapping, staying in localization: ", e.what());
      return true;
    }
    if (!warning.empty())
      ROS_WARN("%s: %s", pnh_.getNamespace().c_str(), warning.c_str());
    localizing_ = false;
    localized_place_ = omni_topo_slam::kNoPlace;
    res.message = concat(
        "mode mapping: frames extend the map (", session_->map().numPlaces(), " places) in a new session",
        session_->hasDatabase() && !session_->databaseReadOnly() ? concat(" stored in '", session_->databasePath(), "'")
                                                                 : std::string(" in memory only"));
  }
  ++map_version_;
  map_dirty_ = true;
  res.success = true;
  res.mode = current();
  ROS_INFO("%s: %s", pnh_.getNamespace().c_str(), res.message.c_str());
  return true;
}

bool TopoSlamRos::reset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  std::lock_guard<std::mutex> lock(map_mutex_);
  const std::size_t places = session_->map().numPlaces();
  const std::string error = session_->reset();
  ++map_version_;
  map_dirty_ = true;
  res.success = error.empty();
  res.message = error.empty() ? concat("map cleared (", places, " places removed)")
                              : concat("map cleared in memory, but ", error);
  ROS_INFO("%s: %s", pnh_.getNamespace().c_str(), res.message.c_str());
  return true;
}

bool TopoSlamRos::pause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  const bool was_paused = paused_.exchange(true);
  res.success = true;
  res.message = was_paused ? "already paused" : "paused: frames are counted but not processed";
  return true;
}

bool TopoSlamRos::resume(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  const bool was_paused = paused_.exchange(false);
  res.success = true;
  res.message = was_paused ? "resumed" : "not paused";
  return true;
}

void TopoSlamRos::reconfigure(omni_topo_slam::TopoSlamConfig& config, std::uint32_t level)
{
  if (level == 0)
    return;  // nothing differs from the values in force (a plain read of the config)
  // This callback is the only writer of config_ and the server serialises it: reading needs no lock.
  NodeConfig next = config_;
  applyConfig(config, next);
  const std::string changes = changedParams(config_, next);
  try
  {
    validate(next);  // the ranges and cross-checks of the start-up
    // Between two frames, as ~reset and ~set_mode: the worker holds the lock for a whole frame.
    std::lock_guard<std::mutex> lock(map_mutex_);
    session_->setMapParams(next.params.map);
    config_.params.map = next.params.map;
  }
  catch (const std::invalid_argument& e)
  {
    ROS_WARN("%s: dynamic_reconfigure: refused %s: %s; the values in force stay", pnh_.getNamespace().c_str(),
             changes.c_str(), e.what());
    config = configOf(config_);  // what the server stores and answers
    return;
  }
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    if (next.node.max_rate_hz != config_.node.max_rate_hz)
      rate_throttle_ = StampThrottle(next.node.max_rate_hz);
    config_.params.runtime.process_every_n = next.params.runtime.process_every_n;
    config_.node.max_rate_hz = next.node.max_rate_hz;
  }
  if (!changes.empty())
    ROS_INFO("%s: dynamic_reconfigure: %s", pnh_.getNamespace().c_str(), changes.c_str());
}

// ---------------------------------------------------------------------------------------------
// Diagnostics
// ---------------------------------------------------------------------------------------------

std::string TopoSlamRos::inputProblem() const
{
  ros::master::V_TopicInfo topics;
  if (!ros::master::getTopics(topics))
    return "";
  const auto typeOf = [&topics](const std::string& name) -> std::string {
    for (const auto& t : topics)
      if (t.name == name)
        return t.datatype;
    return "";
  };
  const std::string kImage = "sensor_msgs/Image";
  const std::string kCompressed = "sensor_msgs/CompressedImage";
  const std::string suffix = "/compressed";
  const bool compressed = config_.node.image_transport == "compressed";
  const std::string base = compressed ? image_topic_.substr(0, image_topic_.size() - suffix.size()) : image_topic_;
  const std::string wanted = compressed ? kCompressed : kImage;
  const std::string type = typeOf(image_topic_);
  const bool base_is_compressed_topic =
      base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0;
  if (type == wanted)
    return "";
  if (!compressed && type == kCompressed)
    return concat(
        image_topic_, " carries ", kCompressed, ", but the node reads ", kImage,
        " with image_transport raw: set image_transport:=compressed (launch argument; parameter ~image_transport)",
        base_is_compressed_topic ? concat(" and remap image to ", base.substr(0, base.size() - suffix.size()),
                                          " (the node adds /compressed)")
                                 : std::string());
  if (!compressed && type.empty() && typeOf(image_topic_ + suffix) == kCompressed)
    return concat("nothing is published on ", image_topic_, ", but ", image_topic_, suffix, " carries ", kCompressed,
                  ": set image_transport:=compressed (launch argument; parameter ~image_transport)");
  if (compressed && type.empty() && base_is_compressed_topic && typeOf(base) == kCompressed)
    return concat("nothing is published on ", image_topic_, ", but ", base, " carries ", kCompressed,
                  ": remap image to ", base.substr(0, base.size() - suffix.size()),
                  " (with image_transport compressed the node reads <image>/compressed)");
  if (compressed && (type.empty() || type == kImage) && typeOf(base) == kImage)
    return concat("nothing ", type.empty() ? "is published" : "compressed is published", " on ", image_topic_, ", but ",
                  base, " carries ", kImage,
                  ": set image_transport:=raw (launch argument; parameter ~image_transport)");
  if (!type.empty())
    return concat(image_topic_, " carries ", type, ", not ", wanted, ": remap image to a topic of panoramas");
  return "";
}

void TopoSlamRos::diagnosticsTimer(const ros::SteadyTimerEvent&)
{
  double silent_s = 0.0;
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    silent_s = msBetween(last_image_time_, Clock::now()) / 1e3;
  }
  // A topic of the wrong type connects no publisher: say what to set instead of "no image".
  std::string problem;
  if (silent_s >= kInputCheckAfter)
    problem = inputProblem();
  {
    std::lock_guard<std::mutex> lock(figures_mutex_);
    input_problem_ = problem;
  }
  if (!problem.empty())
    warnThrottled(true, "input type", problem);
  else if (silent_s >= kNoImageTimeout)
    warnThrottled(false, "no image", concat("no image on ", image_topic_, " for ", std::lround(silent_s), " s"));
  diagnostics_.force_update();
}

void TopoSlamRos::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  const auto now = Clock::now();
  double silent_s = 0.0;
  {
    std::lock_guard<std::mutex> lock(input_mutex_);
    silent_s = msBetween(last_image_time_, now) / 1e3;
  }
  double latency = 0.0;
  double latency_max = 0.0;
  double processing = 0.0;
  std::string input_problem;
  std::int64_t dropped_since = 0;
  {
    std::lock_guard<std::mutex> lock(figures_mutex_);
    input_problem = input_problem_;
    latency = mean(latency_ms_);
    latency_max = latency_ms_.empty() ? 0.0 : *std::max_element(latency_ms_.begin(), latency_ms_.end());
    processing = mean(processing_ms_);
    const std::int64_t dropped = dropped_;
    dropped_since = dropped - dropped_at_last_diagnostics_;
    dropped_at_last_diagnostics_ = dropped;
  }
  std::size_t places = 0;
  std::size_t frames = 0;
  std::string store_error;
  std::int64_t unsaved_frames = 0;
  std::string database = "none (memory only)";
  std::string database_path;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    places = session_->map().numPlaces();
    frames = session_->map().numFrames();
    store_error = session_->health().error;
    unsaved_frames = session_->health().unsaved_frames;
    if (session_->hasDatabase())
    {
      database_path = session_->databasePath();
      database = database_path + (session_->databaseReadOnly() ? " (read-only)" : "");
    }
  }

  if (!store_error.empty())
    status.summaryf(DiagnosticStatus::ERROR, "database write failing (%ld frames not stored): %s",
                    static_cast<long>(unsaved_frames), store_error.c_str());
  else if (!input_problem.empty())
    status.summary(DiagnosticStatus::ERROR, input_problem);
  else if (silent_s >= kNoImageTimeout)
    status.summaryf(DiagnosticStatus::WARN, "no image on %s for %.0f s", image_topic_.c_str(), silent_s);
  else if (paused_)
    status.summary(DiagnosticStatus::OK, "paused");
  else
    status.summaryf(DiagnosticStatus::OK, "%s: %zu places", localizing_ ? "localization" : "mapping", places);

  // diagnostic_updater's frequency check of the input (received images, by ROS time) and stamp
  // check of the processed frames (now - stamp). Their "no data" outcomes are left to the
  // "no image" warning above: a node waiting for a bag is not failing.
  diagnostic_updater::DiagnosticStatusWrapper rate;
  input_rate_.run(rate);
  if (rate.level == DiagnosticStatus::WARN)
    status.mergeSummaryf(DiagnosticStatus::WARN,
                         "input rate %s on %s (diagnostics_min_rate_hz %g, diagnostics_max_rate_hz %g)",
                         rate.message == "Frequency too high." ? "too high" : "too low", image_topic_.c_str(),
                         config_.node.diagnostics_min_rate_hz, config_.node.diagnostics_max_rate_hz);
  std::string rate_hz = "0";
  for (const auto& kv : rate.values)
    if (kv.key == "Actual frequency (Hz)")
      rate_hz = kv.value;
  diagnostic_updater::DiagnosticStatusWrapper delay;
  frame_delay_.run(delay);
  if (delay.level > DiagnosticStatus::OK && delay.message != "No data since last update.")
    status.mergeSummaryf(DiagnosticStatus::WARN, "frame stamps: %s (diagnostics_max_delay %g s)%s",
                         delay.message.c_str(), config_.node.diagnostics_max_delay,
                         delay.message.find("past") != std::string::npos ? ": the node lags its input" : "");
  // Frames lost or waiting: the input outruns the pipeline.
  if (dropped_since > 0)
    status.mergeSummaryf(DiagnosticStatus::WARN,
                         "%ld frames dropped since the last update (queue full): the input is faster than the "
                         "pipeline; set ~max_rate_hz or ~process_every_n",
                         static_cast<long>(dropped_since));
  const std::size_t waiting = queue_.size();
  if (queue_.capacity() > 1 && 2 * waiting >= queue_.capacity())
    status.mergeSummaryf(DiagnosticStatus::WARN, "backlog: %zu of %zu queue places taken", waiting, queue_.capacity());

  status.add("input topic", image_topic_);
  status.add("input rate [Hz]", rate_hz);
  for (const auto& kv : rate.values)
    status.add("input rate: " + kv.key, kv.value);
  for (const auto& kv : delay.values)
    status.add("frame delay: " + kv.key, kv.value);
  status.add("frames received", received_.load());
  status.add("frames processed", processed_.load());
  status.add("frames rejected", rejected_.load());
  status.add("frames dropped (queue full)", dropped_.load());
  status.add("frames dropped since the last update", dropped_since);
  status.add("queue", concat(waiting, " / ", queue_.capacity()));
  status.addf("latency mean [ms]", "%.1f", latency);
  status.addf("latency max [ms]", "%.1f", latency_max);
  status.addf("processing mean [ms]", "%.1f", processing);
  status.add("places", places);
  status.add("frames in map", frames);
  status.add("database", database);
  status.addf("database size [MB]", "%.3f", databaseBytes(database_path) / 1e6);
  status.add("frames not stored (database write failing)", unsaved_frames);
  status.addf("resident memory [MB]", "%.1f", residentBytes() / 1e6);
  status.add("paused", paused_ ? "true" : "false");
  status.add("mode", localizing_ ? "localization" : "mapping");
}

}  // namespace omni_topo_slam_ros
