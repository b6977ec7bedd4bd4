/**
 * @file topo_slam_ros.h
 * @brief The ROS front-end of the pipeline, shared by `topo_slam_node` and the nodelet.
 *
 * Threads and locks:
 * - The image callback (any spinner thread) only counts the message, converts it and hands it to
 *   a bounded FrameQueue (frame_queue.h: when full, the OLDEST frame is dropped and counted).
 * - One worker thread takes frames in order, looks up the pose (tf), processes the frame, commits
 *   it to the database and only then publishes its PlaceEvent and the map.
 * - Services run on the spinner threads, concurrently with the worker: the pipeline and the
 *   database are guarded by one mutex, so a service waits at most for the frame in flight and a
 *   frame waits for a running service (query_place extracts features under the lock).
 * - dynamic_reconfigure (~set_parameters, cfg/TopoSlam.cfg) changes the map's thresholds the
 *   same way, under that mutex, so a change takes effect between two frames, never inside one;
 *   ~process_every_n and ~max_rate_hz change under the input lock and apply to the next image.
 *   The server holds each value to its range; a change the registries' validation (params.h,
 *   node_params.h) refuses (recompute_threshold above join_threshold) is refused whole, with a warning, and the
 *   server reports the values still in force.
 *
 * Frame indices: the index of a message is the number of image messages received before it,
 * counting those skipped by ~process_every_n, those received while paused, rejected and dropped
 * ones. A node that continues a stored map (~database, ~load_map) numbers new frames after the
 * map's last frame, so indices stay unique across sessions.
 *
 * The latched ~map is published at once when the place changes (new place, loop closure, a move
 * to another place, a new representative) and otherwise at most every kMapPeriod; a timer sends
 * any change still pending, so the last state always arrives. ~markers follow the map while
 * someone subscribes. Stamps that go backwards (a looped bag) are warned about (throttled), the
 * tf buffer is cleared, and the frames are processed with their indices still counting up.
 * Repeated warnings are throttled per kind of problem (LogThrottle), so a stream of one bad
 * encoding does not hide a truncated image.
 *
 * The map, its database and what happens when a write fails belong to the MapSession
 * (core/session.h), shared with topo_slam_offline. Here: a failed write stops nothing, a
 * throttled error names the database, the frame and the cause, PlaceEvent.unsaved_frames counts
 * the frames the database lacks, and /diagnostics turns ERROR; ~save_map to another path writes
 * the whole map in memory.
 */
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <boost/thread/recursive_mutex.hpp>

#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/frame_queue.h"
#include "omni_topo_slam/ros/log_throttle.h"
#include "omni_topo_slam/ros/messages.h"
#include "omni_topo_slam/ros/node_params.h"

namespace dynamic_reconfigure
{
template <class ConfigType>
class Server;
}  // namespace dynamic_reconfigure

namespace omni_topo_slam
{
class TopoSlamConfig;  // generated from cfg/TopoSlam.cfg
}  // namespace omni_topo_slam

namespace omni_topo_slam_ros
{
/** @brief Online topological SLAM on an image topic: the node and the nodelet construct this. */
class TopoSlamRos
{
public:
  /**
   * @brief Does all set-up: loads and echoes the parameters, opens (or creates) ~database and
   * continues its map, subscribes, advertises, starts the worker.
   * @param nh namespace of the `image` topic
   * @param pnh private namespace: parameters, published topics, services
   * @throws std::invalid_argument for an invalid parameter, std::runtime_error for an unusable
   * database (both after a ROS_FATAL naming the problem)
   */
  TopoSlamRos(ros::NodeHandle nh, ros::NodeHandle pnh);
  /// Stops the callbacks, lets the worker finish the frame in flight, closes the database.
  ~TopoSlamRos();
  TopoSlamRos(const TopoSlamRos&) = delete;
  TopoSlamRos& operator=(const TopoSlamRos&) = delete;

private:
  using FrameIndex = omni_topo_slam::FrameIndex;
  using Clock = std::chrono::steady_clock;

  // --- set-up
  /// Opens the session on ~database (~new_map sets an old one aside first).
  void openSession();
  void advertise();

  // --- input (spinner threads)
  void imageCallback(const sensor_msgs::ImageConstPtr& msg);
  void compressedCallback(const sensor_msgs::CompressedImageConstPtr& msg);
  /// Counts a message and returns its frame index, or nullopt if it is not to be processed.
  std::optional<FrameIndex> admit(const std_msgs::Header& header);
  void handOver(ImageConversion converted, const std_msgs::Header& header, FrameIndex frame);
  void reject(FrameIndex frame, const std::string& why);
  /// ROS_WARN (or ROS_ERROR) unless a message of the same kind went out in the last few seconds
  /// of wall time (ROS_*_THROTTLE would count simulated time, which stops with a paused bag).
  void warnThrottled(bool error, const std::string& kind, const std::string& message);

  // --- worker
  void workerLoop();
  void processFrame(QueuedFrame frame);
  /// Localisation mode: ranks the map's places for the frame and publishes the best (or
  /// unknown); the map is not changed.
  void localizeFrame(const QueuedFrame& frame);
  /// The place of the last frame: mapped, or recognised in localisation; caller holds map_mutex_.
  omni_topo_slam::PlaceId currentPlace() const;
  std::optional<omni_topo_slam::Pose2D> lookupPose(const ros::Time& stamp, FrameIndex frame);
  /// The next frame index must follow the map's last frame; caller holds map_mutex_.
  void continueFrameIndices();
  /// A service's map file: resolved in ~map_folder (or anywhere with ~allow_any_path), and
  /// `problem` set if it is not allowed or (must_exist) not there.
  std::string serviceMapPath(const std::string& requested, bool must_exist, std::string& problem) const;
  /// After a load or a merge replaced the map: frames queued before are dropped, numbering goes
  /// on after the map's last frame, and ~map is republished; caller holds map_mutex_.
  void mapReplaced();

  // --- output
  /// Publishes ~map (and ~markers if subscribed) from a fresh snapshot.
  void publishMap();
  void mapTimer(const ros::SteadyTimerEvent&);
  /// The map message of a snapshot (header: last frame's stamp, ~map_frame).
  omni_topo_slam::TopologicalMap mapMsg(const omni_topo_slam::MapSnapshot& snapshot,
                                        omni_topo_slam::PlaceId current) const;

  // --- services
  bool getCurrentPlace(omni_topo_slam::GetCurrentPlace::Request& req, omni_topo_slam::GetCurrentPlace::Response& res);
  bool queryPlace(omni_topo_slam::QueryPlace::Request& req, omni_topo_slam::QueryPlace::Response& res);
  bool getMap(omni_topo_slam::GetMap::Request& req, omni_topo_slam::GetMap::Response& res);
  bool saveMap(omni_topo_slam::SaveMap::Request& req, omni_topo_slam::SaveMap::Response& res);
  bool loadMap(omni_topo_slam::LoadMap::Request& req, omni_topo_slam::LoadMap::Response& res);
  bool mergeMap(omni_topo_slam::MergeMap::Request& req, omni_topo_slam::MergeMap::Response& res);
  bool setLabel(omni_topo_slam::SetLabel::Request& req, omni_topo_slam::SetLabel::Response& res);
  bool getPlaceImage(omni_topo_slam::GetPlaceImage::Request& req, omni_topo_slam::GetPlaceImage::Response& res);
  bool getRoute(omni_topo_slam::GetRoute::Request& req, omni_topo_slam::GetRoute::Response& res);
  bool setMode(omni_topo_slam::SetMode::Request& req, omni_topo_slam::SetMode::Response& res);
  bool reset(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool pause(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool resume(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  /// dynamic_reconfigure's callback (spinner thread, serialised by reconfigure_mutex_): validates
  /// the live parameters and applies them between frames; a refused change resets `config` to
  /// the values in force.
  void reconfigure(omni_topo_slam::TopoSlamConfig& config, std::uint32_t level);

  // --- diagnostics
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  /// What is wrong with the input topic according to the master (a wrong type, the image
  /// transport to set), or "" if nothing is known to be wrong.
  std::string inputProblem() const;
  void diagnosticsTimer(const ros::SteadyTimerEvent&);

  ros::NodeHandle nh_;
  ros::NodeHandle pnh_;
  /// Loaded at start: the core's parameters and the node's. The live ones change only in
  /// reconfigure(): params.map under map_mutex_, params.runtime.process_every_n and
  /// node.max_rate_hz under input_mutex_.
  NodeConfig config_;
  std::string map_folder_;   ///< ~map_folder, expanded: where the map services may read and write
  std::string image_topic_;  ///< resolved input topic, for messages

  // The map: pipeline and database in one session, guarded by map_mutex_ (worker and services).
  mutable std::mutex map_mutex_;
  std::unique_ptr<omni_topo_slam::MapSession> session_;
  // Localisation mode (~mode, ~set_mode): frames are only recognised. The flag is read by the
  // worker without the lock; the fields below it are guarded by map_mutex_.
  std::atomic<bool> localizing_{ false };
  omni_topo_slam::PlaceId localized_place_ = omni_topo_slam::kNoPlace;  ///< the last frame's, kNoPlace: unknown
  double localized_similarity_ = 0.0;
  std::uint64_t map_version_ = 0;  ///< bumped on every change (orders map publishing)

  // Input state.
  std::atomic<FrameIndex> next_frame_{ 0 };
  /// Bumped when a load replaces the map: frames queued before belong to the old one.
  std::atomic<std::uint64_t> generation_{ 0 };
  std::atomic<bool> paused_{ false };
  std::mutex input_mutex_;  ///< guards the fields below and config_'s live input ones
  double last_stamp_ = 0.0;
  Clock::time_point last_image_time_;
  StampThrottle rate_throttle_;  ///< ~max_rate_hz
  // diagnostic_updater's checks: input frequency (ticked per received image, bounds
  // ~diagnostics_min/max_rate_hz) and stamp delay (ticked per processed frame, ~diagnostics_max_delay).
  double diagnostics_min_rate_;
  double diagnostics_max_rate_;
  diagnostic_updater::FrequencyStatus input_rate_;
  diagnostic_updater::TimeStampStatus frame_delay_;
  FrameQueue queue_;
  std::thread worker_;
  std::atomic<bool> stopping_{ false };

  // Counters and figures for events and diagnostics.
  std::atomic<std::int64_t> received_{ 0 };
  std::atomic<std::int64_t> processed_{ 0 };
  std::atomic<std::int64_t> rejected_{ 0 };
  std::atomic<std::int64_t> dropped_{ 0 };
  LogThrottle warnings_;              ///< per-kind throttling of every repeating warning
  std::mutex figures_mutex_;          ///< guards the fields below
  std::deque<double> latency_ms_;     ///< arrival to publication, recent frames
  std::deque<double> processing_ms_;  ///< pipeline time, recent frames
  std::int64_t dropped_at_last_diagnostics_ = 0;
  std::string input_problem_;  ///< inputProblem() at the last diagnostics tick

  // ROS interface.
  image_transport::ImageTransport it_;
  image_transport::Subscriber image_sub_;
  ros::Subscriber compressed_sub_;
  ros::Publisher place_pub_;
  ros::Publisher map_pub_;
  ros::Publisher markers_pub_;
  image_transport::Publisher debug_pub_;
  std::vector<ros::ServiceServer> services_;
  boost::recursive_mutex reconfigure_mutex_;  ///< the reconfigure server's (held during its callback)
  std::unique_ptr<dynamic_reconfigure::Server<omni_topo_slam::TopoSlamConfig>> reconfigure_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  /// ~place_frame at the current place, latched on /tf_static (null: ~place_frame is empty).
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> place_broadcaster_;
  std::optional<geometry_msgs::Transform> sent_place_;  ///< last broadcast (guarded by publish_mutex_)
  diagnostic_updater::Updater diagnostics_;
  ros::SteadyTimer map_timer_;
  ros::SteadyTimer diagnostics_timer_;

  // Map publishing: immediate on place changes, otherwise throttled; a timer sends the rest.
  std::mutex publish_mutex_;  ///< guards the two fields below
  std::uint64_t published_version_ = 0;
  Clock::time_point last_map_publish_;
  std::atomic<bool> map_dirty_{ false };
};

}  // namespace omni_topo_slam_ros
