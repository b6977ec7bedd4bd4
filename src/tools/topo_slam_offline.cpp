/**
 * @file topo_slam_offline.cpp
 * @brief The node's pipeline on a bag or a folder of images, without a ROS master, as fast as
 * the machine allows. Writes the map JSON, the SQLite database and a per-frame CSV; shows a
 * progress bar on stderr and prints a per-stage timing summary at the end.
 *
 * The map and its database are a MapSession, as in the node: an existing database is continued in
 * a new session, database_max_mb bounds it, and a write that fails (a full disk) stops nothing:
 * the run goes on in memory, later frames retry, and the map JSON holds every frame. The exit
 * status is 1 if the database still lacks frames at the end.
 */
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/debug_image.h"
#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/stats.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/node_params.h"
#include "omni_topo_slam/ros/visualization.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"
#include "omni_topo_slam/tools/command_line.h"

namespace fs = std::filesystem;
using namespace omni_topo_slam;

namespace
{
/** @brief Command-line options. */
struct Options
{
  std::string bag, topic = "/camera/image_raw", images, synthetic, config, out_map = "map.json", db, frames_csv,
                   debug_dir, map_frame, base_frame;
  synth::SynthOptions synth;
  double rate = 5.0;
  int every = 0;
  long max_frames = 0;
  int debug_every = 25;
  int reference_mser = 0;
  bool quiet = false;
  long long seed = 1;  ///< read signed, so that a negative seed is refused instead of wrapped
};

/// Declares every option of the tool on `cli`, bound to `o`.
void declareOptions(omni_topo_slam_tools::CommandLine& cli, Options& o)
{
  namespace po = omni_topo_slam_tools::po;
  const synth::SynthOptions d;
  cli.options().add_options()("bag", po::value(&o.bag)->value_name("FILE"),
                              "input bag (sensor_msgs/Image or sensor_msgs/CompressedImage on --topic)")(
      "topic", po::value(&o.topic)->value_name("TOPIC")->default_value(o.topic), "image topic in the bag")(
      "map-frame", po::value(&o.map_frame)->value_name("FRAME"),
      "with --bag: each frame's pose is looked up in the bag's /tf and /tf_static, --base-frame in FRAME, "
      "at the frame's stamp (default: the config's map_frame)")("base-frame",
                                                                po::value(&o.base_frame)->value_name("FRAME"),
                                                                "the robot's frame (default: the config's base_frame)")(
      "images", po::value(&o.images)->value_name("DIR"),
      "input folder of images (png, jpg, ...), processed in name order")(
      "synthetic", po::value(&o.synthetic)->value_name("WORLD"),
      "frames of make_synthetic_bag's WORLD (campus, corridors, museum), rendered in memory and handed over as "
      "sensor_msgs/Image bgr8 messages, as from a raw bag")(
      "seed", po::value(&o.seed)->value_name("N")->default_value(static_cast<long long>(d.seed)), "--synthetic: seed")(
      "laps", po::value(&o.synth.laps)->value_name("N")->default_value(d.laps), "--synthetic: laps")(
      "width", po::value(&o.synth.width)->value_name("W")->default_value(d.width), "--synthetic: panorama width (px)")(
      "height", po::value(&o.synth.height)->value_name("H")->default_value(d.height),
      "--synthetic: panorama height (px)")(
      "rate", po::value(&o.rate)->value_name("HZ")->default_value(o.rate),
      "stamps for --images (frame i at i / HZ s) and the frame rate of --synthetic")(
      "config", po::value(&o.config)->value_name("FILE"), "parameters (flat YAML, see config/default.yaml)")(
      "every", po::value(&o.every)->value_name("N"), "process one frame in N (default: the config's process_every_n)")(
      "max-frames", po::value(&o.max_frames)->value_name("N")->default_value(0), "stop after N input frames (0 = all)")(
      "out-map", po::value(&o.out_map)->value_name("FILE")->default_value(o.out_map), "map JSON to write")(
      "db", po::value(&o.db)->value_name("FILE"), "SQLite map database; an existing one is continued in a new session")(
      "frames-csv", po::value(&o.frames_csv)->value_name("FILE"),
      "one line per processed frame: decision, counts, ms per stage")(
      "debug-dir", po::value(&o.debug_dir)->value_name("DIR"),
      "write a segmentation/features picture of every N-th processed frame")(
      "debug-every", po::value(&o.debug_every)->value_name("N")->default_value(o.debug_every), "N of --debug-dir")(
      "reference-mser", po::value(&o.reference_mser)->value_name("N")->default_value(0),
      "every N-th processed frame, also time one cv::MSER::detectRegions (OpenCV's defaults) on the full grey "
      "frame and print the ratio of the median frame time to it (0 = off; not counted in the frame times)")(
      "quiet", po::bool_switch(&o.quiet), "no progress bar (there is none when stderr is not a terminal)")(
      "dump-config", "print every parameter with its default as YAML and exit");
}

/// Checks the parsed options (exactly one input, ranges); @throws UsageError.
void checkOptions(Options& o, const omni_topo_slam_tools::po::variables_map& vm)
{
  using omni_topo_slam_tools::UsageError;
  if (int(!o.bag.empty()) + int(!o.images.empty()) + int(!o.synthetic.empty()) != 1)
    throw UsageError("give exactly one of --bag, --images or --synthetic");
  if (o.rate <= 0 || o.every < 0 || o.max_frames < 0 || o.debug_every < 1 || o.reference_mser < 0)
    throw UsageError("--rate must be > 0; --every, --max-frames, --reference-mser >= 0; --debug-every >= 1");
  if (o.bag.empty() && (vm.count("map-frame") || vm.count("base-frame")))
    throw UsageError("--map-frame and --base-frame apply to --bag only");
  if (o.seed < 0)
    throw UsageError("--seed must be >= 0");
  o.synth.seed = static_cast<std::uint64_t>(o.seed);
  if (!o.synthetic.empty())
  {
    o.synth.world = o.synthetic;
    o.synth.rate_hz = o.rate;
    try
    {
      o.synth.validate();
    }
    catch (const std::invalid_argument& e)
    {
      throw UsageError(e.what());
    }
  }
}

/** @brief A source of frames: a bag topic or an image folder, in order. */
class FrameSource
{
public:
  virtual ~FrameSource() = default;
  /// Total input frames if known (for the progress bar).
  virtual std::size_t size() const = 0;
  /// Next frame; false at the end. `error` is set (and image empty) for an unusable frame.
  /// `decode_ms` is the time spent turning the stored message or file into the image.
  virtual bool next(cv::Mat& image, double& stamp, std::string& error, double& decode_ms) = 0;
};

class BagSource : public FrameSource
{
public:
  BagSource(const std::string& path, const std::string& topic)
  {
    bag_.open(path, rosbag::bagmode::Read);
    view_ = std::make_unique<rosbag::View>(bag_, rosbag::TopicQuery(topic));
    if (view_->size() == 0)
      throw std::runtime_error("bag '" + path + "' has no messages on topic '" + topic + "'");
    it_ = view_->begin();
  }
  std::size_t size() const override { return view_->size(); }
  bool next(cv::Mat& image, double& stamp, std::string& error, double& decode_ms) override
  {
    if (it_ == view_->end())
      return false;
    const auto start = std::chrono::steady_clock::now();
    const rosbag::MessageInstance& m = *it_;
    image.release();
    error.clear();
    stamp = m.getTime().toSec();
    if (auto raw = m.instantiate<sensor_msgs::Image>())
    {
      stamp = raw->header.stamp.toSec();
      auto converted = omni_topo_slam_ros::imageToCv(*raw);
      if (converted.ok())
        image = converted.image;
      else
        error = converted.error;
    }
    else if (auto compressed = m.instantiate<sensor_msgs::CompressedImage>())
    {
      stamp = compressed->header.stamp.toSec();
      auto converted = omni_topo_slam_ros::compressedToCv(*compressed);
      if (converted.ok())
        image = converted.image;
      else
        error = converted.error;
    }
    else
    {
      error = "message of type " + m.getDataType() + " is not an image";
    }
    ++it_;
    decode_ms = msSince(start);
    return true;
  }

private:
  rosbag::Bag bag_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
};

/**
 * @brief Poses from a bag's tf: every /tf and /tf_static message of the bag in one buffer that
 * spans the whole bag, so a frame's pose is interpolated between the transforms around its stamp
 * (the later one may come after the image in the bag).
 */
class BagPoses
{
public:
  BagPoses(const std::string& path, std::string map_frame, std::string base_frame)
    : map_frame_(std::move(map_frame)), base_frame_(std::move(base_frame))
  {
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{ "/tf", "/tf_static" }));
    const double span = view.size() > 0 ? (view.getEndTime() - view.getBeginTime()).toSec() : 0.0;
    buffer_ = std::make_unique<tf2::BufferCore>(ros::Duration(span + kCacheMargin));
    for (const rosbag::MessageInstance& m : view)
      if (const auto tf = m.instantiate<tf2_msgs::TFMessage>())
        for (const auto& t : tf->transforms)
        {
          buffer_->setTransform(t, "bag", m.getTopic() == "/tf_static");
          ++transforms_;
        }
  }
  std::size_t transforms() const { return transforms_; }
  /// The pose of base_frame in map_frame at `stamp`, or nullopt (with `error` set).
  std::optional<Pose2D> at(double stamp, std::string& error) const
  {
    try
    {
      return omni_topo_slam_ros::poseFromTransform(
          buffer_->lookupTransform(map_frame_, base_frame_, omni_topo_slam_ros::timeToMsg(stamp)).transform);
    }
    catch (const tf2::TransformException& e)
    {
      error = e.what();
      return std::nullopt;
    }
  }

private:
  /// Seconds of tf kept beyond the bag's span.
  static constexpr double kCacheMargin = 60.0;
  std::string map_frame_;
  std::string base_frame_;
  std::unique_ptr<tf2::BufferCore> buffer_;
  std::size_t transforms_ = 0;
};

bool bagHasTf(const std::string& path)
{
  rosbag::Bag bag(path, rosbag::bagmode::Read);
  return rosbag::View(bag, rosbag::TopicQuery(std::vector<std::string>{ "/tf", "/tf_static" })).size() > 0;
}

class FolderSource : public FrameSource
{
public:
  FolderSource(const std::string& dir, double rate) : rate_(rate)
  {
    if (!fs::is_directory(dir))
      throw std::runtime_error("'" + dir + "' is not a folder");
    for (const auto& entry : fs::directory_iterator(dir))
    {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (entry.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
                                      ext == ".tif" || ext == ".tiff" || ext == ".ppm" || ext == ".pgm"))
        files_.push_back(entry.path().string());
    }
    std::sort(files_.begin(), files_.end());
    if (files_.empty())
      throw std::runtime_error("folder '" + dir + "' holds no images");
  }
  std::size_t size() const override { return files_.size(); }
  bool next(cv::Mat& image, double& stamp, std::string& error, double& decode_ms) override
  {
    if (next_ >= files_.size())
      return false;
    const std::string& file = files_[next_];
    stamp = static_cast<double>(next_) / rate_;
    const auto start = std::chrono::steady_clock::now();
    image = cv::imread(file, cv::IMREAD_COLOR);
    decode_ms = msSince(start);
    error = image.empty() ? "cannot decode image file '" + file + "'" : "";
    ++next_;
    return true;
  }

private:
  std::vector<std::string> files_;
  std::size_t next_ = 0;
  double rate_;
};

/// A generated world rendered frame by frame. Each frame becomes a bgr8 sensor_msgs/Image and
/// goes through the node's conversion, as a raw bag's message does (rendering is not timed).
class SyntheticSource : public FrameSource
{
public:
  explicit SyntheticSource(const synth::SynthOptions& options) : sequence_(options) {}
  std::size_t size() const override { return sequence_.size(); }
  bool next(cv::Mat& image, double& stamp, std::string& error, double& decode_ms) override
  {
    if (next_ >= sequence_.size())
      return false;
    const synth::SequenceFrame& frame = sequence_.frame(next_);
    std_msgs::Header header;
    header.seq = static_cast<std::uint32_t>(next_);
    header.stamp.fromSec(frame.truth.stamp);
    header.frame_id = "camera";
    const sensor_msgs::ImagePtr msg = omni_topo_slam_ros::imageFromCv(sequence_.renderFrame(next_), header);
    const auto start = std::chrono::steady_clock::now();
    auto converted = omni_topo_slam_ros::imageToCv(*msg);
    image = converted.ok() ? converted.image : cv::Mat();
    error = converted.ok() ? "" : converted.error;
    decode_ms = msSince(start);
    stamp = frame.truth.stamp;
    ++next_;
    return true;
  }

private:
  synth::SyntheticSequence sequence_;
  std::size_t next_ = 0;
};

/// Milliseconds of one cv::MSER::detectRegions with OpenCV's defaults on the grey frame.
double referenceMserMs(const cv::Mat& image)
{
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  const auto mser = cv::MSER::create();
  std::vector<std::vector<cv::Point>> regions;
  std::vector<cv::Rect> boxes;
  const auto start = std::chrono::steady_clock::now();
  mser->detectRegions(grey, regions, boxes);
  return msSince(start);
}

void writeCsvHeader(std::ostream& os, const std::vector<std::string>& stages)
{
  os << "frame,stamp,place,new_place,loop_closure,low_confidence,similarity,num_regions,num_features,"
        "num_tentative,num_inliers,num_compared";
  for (const auto& s : stages)
    os << ",ms_" << s;
  os << ",ms_total,ms_wall\n";
}

void writeCsvRow(std::ostream& os, const FrameResult& r, const StageTimes& times,
                 const std::vector<std::string>& stages, double wall_ms)
{
  const FrameRecord& f = r.record;
  os << f.frame << ',' << std::fixed << std::setprecision(3) << f.stamp << ',' << f.node << ',' << f.new_place << ','
     << f.loop_closure << ',' << f.low_confidence << ',' << std::setprecision(4) << f.similarity << ',' << r.num_regions
     << ',' << r.num_features << ',' << r.num_tentative << ',' << r.num_inliers << ',' << r.decision.num_compared
     << std::setprecision(2);
  for (const auto& s : stages)
    os << ',' << times.get(s);
  os << ',' << times.total() << ',' << wall_ms << '\n';
}

int run(const Options& o)
{
  // The config is the node's (config/default.yaml): the core's keys and the node's. Of the node's,
  // only map_frame and base_frame (the bag's tf) mean something here; all are validated as the
  // node validates them.
  omni_topo_slam_ros::NodeConfig config;
  if (!o.config.empty())
    omni_topo_slam_ros::loadConfigYaml(o.config, config);
  Params& params = config.params;
  if (o.every > 0)
    params.runtime.process_every_n = o.every;
  omni_topo_slam_ros::validate(config);
  SessionOptions session_options;
  session_options.database = o.db;
  session_options.database_max_mb = params.runtime.database_max_mb;
  // session_stamp unset: a continued database records its new session at the first frame's stamp.
  const auto open_start = std::chrono::steady_clock::now();
  MapSession session(params, session_options);  // validates
  const double open_ms = msSince(open_start);
  session.setKeepDetails(!o.debug_dir.empty());
  const Pipeline& pipeline = session.pipeline();
  if (session.continued())
    std::cerr << "continuing the map in '" << o.db << "' in session " << pipeline.map().session() << ": "
              << pipeline.map().numPlaces() << " places, " << pipeline.map().numFrames()
              << " frames (opened and loaded in " << std::fixed << std::setprecision(0) << open_ms << " ms)\n"
              << std::defaultfloat;
  if (!o.debug_dir.empty())
    fs::create_directories(o.debug_dir);

  std::unique_ptr<FrameSource> source;
  std::unique_ptr<BagPoses> poses;
  if (!o.bag.empty())
  {
    source = std::make_unique<BagSource>(o.bag, o.topic);
    const std::string map_frame = o.map_frame.empty() ? config.node.map_frame : o.map_frame;
    const std::string base_frame = o.base_frame.empty() ? config.node.base_frame : o.base_frame;
    if (map_frame.empty() != base_frame.empty())
      throw omni_topo_slam_tools::UsageError("give both --map-frame and --base-frame (or neither)");
    if (!map_frame.empty())
    {
      poses = std::make_unique<BagPoses>(o.bag, map_frame, base_frame);
      if (poses->transforms() == 0)
        throw std::runtime_error("bag '" + o.bag + "' has no /tf or /tf_static: no poses for " + map_frame + " -> " +
                                 base_frame + " (drop --map-frame and --base-frame)");
    }
    else if (bagHasTf(o.bag))
    {
      std::cerr << "topo_slam_offline: the bag has tf; give --map-frame and --base-frame (e.g. map, base_link) "
                   "for place poses\n";
    }
  }
  else if (!o.images.empty())
    source = std::make_unique<FolderSource>(o.images, o.rate);
  else
    source = std::make_unique<SyntheticSource>(o.synth);

  std::ofstream csv;
  std::vector<std::string> stages;
  TimingSummary timing;
  ProgressBar progress(o.max_frames > 0 ? std::min<std::size_t>(source->size(), o.max_frames) : source->size(),
                       !o.quiet);
  // Frame indices continue after the frames of a continued map.
  const FrameIndex first = session.nextFrameIndex();
  cv::Mat image;
  double stamp = 0.0;
  std::string error;
  double decode_ms = 0.0;
  long rejected = 0;
  long without_pose = 0;
  std::vector<double> reference_ms;
  for (FrameIndex i = 0; (o.max_frames == 0 || i < o.max_frames) && source->next(image, stamp, error, decode_ms); ++i)
  {
    progress.update(static_cast<std::size_t>(i + 1), concat(pipeline.map().numPlaces(), " places"));
    if (i % params.runtime.process_every_n != 0)
      continue;
    const FrameIndex frame = first + i;
    if (!error.empty())
    {
      ++rejected;
      log(LogLevel::Warn, concat("frame ", frame, " rejected: ", error));
      continue;
    }
    // Wall time of the frame: decoding, the pipeline and the database commit.
    const auto start = std::chrono::steady_clock::now();
    std::optional<Pose2D> pose;
    if (poses)
    {
      std::string tf_error;
      pose = poses->at(stamp, tf_error);
      if (!pose && ++without_pose == 1)
        log(LogLevel::Warn, concat("frame ", frame, " has no pose in the bag's tf: ", tf_error));
    }
    // The same pictures of kept members as the node stores (~get_place_image).
    const auto thumbnail_start = std::chrono::steady_clock::now();
    std::vector<unsigned char> thumbnail;
    if (session.hasDatabase())
      thumbnail = omni_topo_slam_ros::thumbnailJpeg(image, params.runtime.thumbnail_width);
    const double thumbnail_ms = msSince(thumbnail_start);
    const SessionFrame processed = session.process(FrameInput{ image, stamp, frame, pose }, std::move(thumbnail));
    const FrameResult& r = processed.result;
    if (!r.accepted)
    {
      ++rejected;
      log(LogLevel::Warn, concat("frame ", frame, " rejected: ", r.error));
      continue;
    }
    if (!processed.write_error.empty() && processed.unsaved_frames == 1)
      log(LogLevel::Error, concat("frame ", frame, " is not stored: ", processed.write_error,
                                  ". Mapping continues in memory; every frame retries the database"));
    if (processed.recovered_frames > 0)
      log(LogLevel::Info, concat("the database '", o.db, "' takes writes again: stored the ",
                                 processed.recovered_frames, " frames since frame ", processed.recovered_since));
    StageTimes times;
    times.add("decode", decode_ms);
    times.stages.insert(times.stages.end(), r.times.stages.begin(), r.times.stages.end());
    if (session.hasDatabase())
    {
      times.add("thumbnail", thumbnail_ms);
      times.add("storage", processed.storage_ms);
    }
    const double wall_ms = decode_ms + msSince(start);
    timing.add(times, wall_ms);
    if (o.reference_mser > 0 && (timing.frames() - 1) % static_cast<std::size_t>(o.reference_mser) == 0)
      reference_ms.push_back(referenceMserMs(image));
    if (!o.frames_csv.empty())
    {
      if (!csv.is_open())
      {
        csv.open(o.frames_csv);
        if (!csv)
          throw std::runtime_error("cannot write '" + o.frames_csv + "'");
        for (const auto& s : times.stages)
          stages.push_back(s.first);
        writeCsvHeader(csv, stages);
      }
      writeCsvRow(csv, r, times, stages, wall_ms);
    }
    if (!o.debug_dir.empty() && (timing.frames() - 1) % static_cast<std::size_t>(o.debug_every) == 0)
      cv::imwrite((fs::path(o.debug_dir) / concat("frame_", std::setw(6), std::setfill('0'), frame, ".png")).string(),
                  drawFrameDetails(pipeline.lastDetails()));
  }
  progress.finish();

  const MapSnapshot map = pipeline.snapshot();
  writeMapJson(map, o.out_map);
  // One last try for whatever the database lacks, then it is one closed file.
  const SessionClose closed = session.close();
  if (closed.caught_up_frames > 0)
    log(LogLevel::Info, concat("stored the ", closed.caught_up_frames, " frames the database '", o.db, "' lacked"));
  if (!closed.close_error.empty())
    log(LogLevel::Error, closed.close_error);
  int loops = 0;
  for (const auto& f : map.frames)
    loops += f.loop_closure ? 1 : 0;
  std::cout << "processed " << timing.frames() << " frames (" << rejected << " rejected): " << map.nodes.size()
            << " places, " << map.edges.size() << " edges, " << loops << " loop-closure frames\n"
            << "map: " << o.out_map << "\n";
  if (poses)
    std::cout << "poses: from the bag's tf; " << without_pose << " processed frames without one\n";
  if (closed.had_database)
    std::cout << "database: " << o.db << "\n";
  if (!o.frames_csv.empty())
    std::cout << "frames: " << o.frames_csv << "\n";
  timing.print(std::cout);
  if (!reference_ms.empty())
  {
    const double mser_ms = quantile(reference_ms, 0.5);
    std::cout << "reference: cv::MSER::detectRegions on the full " << pipeline.imageSize().width << "x"
              << pipeline.imageSize().height << " grey frame, median of " << reference_ms.size() << ": " << std::fixed
              << std::setprecision(2) << mser_ms << " ms; median frame (wall) / MSER = " << std::setprecision(3)
              << timing.medianWall() / std::max(1e-9, mser_ms) << "\n";
  }
  if (!closed.catch_up_error.empty())
  {
    std::cerr << "topo_slam_offline: " << closed.catch_up_error << "; the map JSON '" << o.out_map
              << "' holds every frame\n";
    return 1;
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  Options options;
  omni_topo_slam_tools::CommandLine cli(
      "topo_slam_offline", "(--bag FILE [--topic TOPIC] | --images DIR | --synthetic WORLD) [options]",
      "Runs the topological SLAM pipeline on every frame of a bag, an image folder (sorted by name) or a\n"
      "generated world rendered in memory, as fast as the machine allows, without a ROS master. Writes the\n"
      "map JSON, optionally the SQLite database and a per-frame CSV; shows a progress bar on a terminal and\n"
      "prints a timing summary per stage at the end.");
  declareOptions(cli, options);
  cli.setEpilogue(
      "Exit status: 0 on success, 1 on runtime errors (unreadable files ..., or a --db that still lacks\n"
      "frames at the end because writes failed: the map JSON holds them), 2 on usage errors.");
  return cli.run(argc, argv, [&](const omni_topo_slam_tools::po::variables_map& vm) {
    if (vm.count("dump-config"))
    {
      omni_topo_slam_ros::writeConfigYaml(omni_topo_slam_ros::NodeConfig{}, std::cout);
      return 0;
    }
    checkOptions(options, vm);
    return run(options);
  });
}
