/**
 * @file topo_slam_offline.cpp
 * @brief The node's pipeline on a bag or a folder of images, without a ROS master, as fast as
 * the machine allows. Writes the map JSON, the SQLite database and a per-frame CSV; shows a
 * progress bar on stderr and prints a per-stage timing summary at the end.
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

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/core/segmentation/draw.h"
#include "omni_topo_slam/core/stats.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/core/storage/map_store.h"
#include "omni_topo_slam/core/synth/synthetic_sequence.h"
#include "omni_topo_slam/ros/conversions.h"

namespace fs = std::filesystem;
using namespace omni_topo_slam;

namespace
{
const char* const kUsage = R"(usage: topo_slam_offline (--bag FILE --topic TOPIC | --images DIR | --synthetic WORLD) [options]

Runs the topological SLAM pipeline on every frame of a bag, an image folder (sorted by name) or
a generated world rendered in memory.
  --bag FILE          input bag (sensor_msgs/Image or sensor_msgs/CompressedImage on --topic)
  --topic TOPIC       image topic in the bag (default /camera/image_raw)
  --images DIR        input folder of images (png, jpg, ...), processed in name order
  --synthetic WORLD   frames of make_synthetic_bag's WORLD (campus, corridors, museum), rendered in memory
                      and handed over as sensor_msgs/Image bgr8 messages, as from a raw bag
  --seed N --laps N --width W --height H
                      the generated sequence (defaults as make_synthetic_bag: 1, 3, 2048, 618)
  --rate HZ           stamps for --images: frame i gets i / HZ seconds (default 5)
  --config FILE       parameters (flat YAML, see config/default.yaml)
  --every N           process one frame in N (default: the config's process_every_n)
  --max-frames N      stop after N input frames (0 = all)
  --out-map FILE      map JSON (default map.json)
  --db FILE           SQLite map database; an existing one is continued in a new session
  --frames-csv FILE   one line per processed frame: decision, counts, ms per stage
  --debug-dir DIR     write a segmentation/features picture of every N-th processed frame
  --debug-every N     (default 25)
  --reference-mser N  every N-th processed frame, also time one cv::MSER::detectRegions (OpenCV's
                      defaults) on the full grey frame, and print the ratio of the median frame
                      time to it (0 = off, the default; not counted in the frame times)
  --quiet             no progress bar
  --dump-config       print every parameter with its default as YAML and exit
  --help              this text
)";

/** @brief Command-line options. */
struct Options
{
  std::string bag, topic = "/camera/image_raw", images, synthetic, config, out_map = "map.json", db, frames_csv,
      debug_dir;
  synth::SynthOptions synth;
  double rate = 5.0;
  int every = 0;
  long max_frames = 0;
  int debug_every = 25;
  int reference_mser = 0;
  bool quiet = false;
};

[[noreturn]] void usageError(const std::string& message)
{
  std::cerr << "topo_slam_offline: " << message << "\n\n" << kUsage;
  std::exit(2);
}

Options parseArgs(int argc, char** argv)
{
  Options o;
  const auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc)
      usageError(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  const auto number = [&](int& i) -> double {
    const std::string name = argv[i];
    const std::string text = value(i);
    try
    {
      std::size_t used = 0;
      const double v = std::stod(text, &used);
      if (used == text.size())
        return v;
    }
    catch (const std::exception&)
    {
    }
    usageError(name + ": '" + text + "' is not a number");
  };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h")
    {
      std::cout << kUsage;
      std::exit(0);
    }
    else if (a == "--dump-config")
    {
      writeParamsYaml(Params{}, std::cout);
      std::exit(0);
    }
    else if (a == "--bag")
      o.bag = value(i);
    else if (a == "--topic")
      o.topic = value(i);
    else if (a == "--images")
      o.images = value(i);
    else if (a == "--synthetic")
      o.synthetic = value(i);
    else if (a == "--seed")
      o.synth.seed = static_cast<std::uint64_t>(number(i));
    else if (a == "--laps")
      o.synth.laps = static_cast<int>(number(i));
    else if (a == "--width")
      o.synth.width = static_cast<int>(number(i));
    else if (a == "--height")
      o.synth.height = static_cast<int>(number(i));
    else if (a == "--rate")
      o.rate = number(i);
    else if (a == "--config")
      o.config = value(i);
    else if (a == "--every")
      o.every = static_cast<int>(number(i));
    else if (a == "--max-frames")
      o.max_frames = static_cast<long>(number(i));
    else if (a == "--out-map")
      o.out_map = value(i);
    else if (a == "--db")
      o.db = value(i);
    else if (a == "--frames-csv")
      o.frames_csv = value(i);
    else if (a == "--debug-dir")
      o.debug_dir = value(i);
    else if (a == "--debug-every")
      o.debug_every = static_cast<int>(number(i));
    else if (a == "--reference-mser")
      o.reference_mser = static_cast<int>(number(i));
    else if (a == "--quiet")
      o.quiet = true;
    else
      usageError("unknown argument '" + a + "'");
  }
  if (int(!o.bag.empty()) + int(!o.images.empty()) + int(!o.synthetic.empty()) != 1)
    usageError("give exactly one of --bag, --images or --synthetic");
  if (o.rate <= 0 || o.every < 0 || o.max_frames < 0 || o.debug_every < 1 || o.reference_mser < 0)
    usageError("--rate must be > 0; --every, --max-frames, --reference-mser >= 0; --debug-every >= 1");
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
      usageError(e.what());
    }
  }
  return o;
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
  os << f.frame << ',' << std::fixed << std::setprecision(3) << f.stamp << ',' << f.node << ',' << f.new_place
     << ',' << f.loop_closure << ',' << f.low_confidence << ',' << std::setprecision(4) << f.similarity << ','
     << r.num_regions << ',' << r.num_features << ',' << r.num_tentative << ',' << r.num_inliers << ','
     << r.decision.num_compared << std::setprecision(2);
  for (const auto& s : stages)
    os << ',' << times.get(s);
  os << ',' << times.total() << ',' << wall_ms << '\n';
}

/// Features (circles) and region boundaries over the frame, for people to look at.
cv::Mat debugPicture(const FrameDetails& d)
{
  cv::Mat picture = d.labels.empty() ? d.image.clone() : drawSegmentation(d.image, d.labels);
  if (picture.channels() == 1)
    cv::cvtColor(picture, picture, cv::COLOR_GRAY2BGR);
  for (const auto& kp : d.features.keypoints)
    cv::circle(picture, kp.pt, std::max(2, static_cast<int>(kp.size / 2)), cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  for (const auto& m : d.match.matches)
    cv::circle(picture, d.features.keypoints[static_cast<std::size_t>(m.query)].pt, 4, cv::Scalar(0, 255, 0), -1,
               cv::LINE_AA);
  return picture;
}

int run(const Options& o)
{
  Params params;
  if (!o.config.empty())
    loadParamsYaml(o.config, params);
  if (o.every > 0)
    params.runtime.process_every_n = o.every;
  Pipeline pipeline(params);  // validates
  pipeline.setKeepDetails(!o.debug_dir.empty());

  std::unique_ptr<MapStore> store;
  if (!o.db.empty())
  {
    const bool existed = fs::exists(o.db);
    store = std::make_unique<MapStore>(o.db, false, params.matching);
    if (existed && !store->empty())
    {
      store->loadInto(pipeline);
      pipeline.startSession();
      std::cerr << "continuing the map in '" << o.db << "' in session " << pipeline.map().session() << ": "
                << pipeline.map().numPlaces() << " places, " << pipeline.map().numFrames() << " frames\n";
    }
  }
  if (!o.debug_dir.empty())
    fs::create_directories(o.debug_dir);

  std::unique_ptr<FrameSource> source;
  if (!o.bag.empty())
    source = std::make_unique<BagSource>(o.bag, o.topic);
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
  const FrameIndex first = pipeline.map().frames().empty() ? 0 : pipeline.map().frames().back().frame + 1;
  cv::Mat image;
  double stamp = 0.0;
  std::string error;
  double decode_ms = 0.0;
  long rejected = 0;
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
    const FrameResult r = pipeline.process(FrameInput{ image, stamp, frame, std::nullopt });
    if (!r.accepted)
    {
      ++rejected;
      log(LogLevel::Warn, concat("frame ", frame, " rejected: ", r.error));
      continue;
    }
    StageTimes times;
    times.add("decode", decode_ms);
    times.stages.insert(times.stages.end(), r.times.stages.begin(), r.times.stages.end());
    if (store)
    {
      const auto commit_start = std::chrono::steady_clock::now();
      store->commitFrame(r, pipeline);
      times.add("storage", msSince(commit_start));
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
                  debugPicture(pipeline.lastDetails()));
  }
  progress.finish();

  const MapSnapshot map = pipeline.snapshot();
  writeMapJson(map, o.out_map);
  int loops = 0;
  for (const auto& f : map.frames)
    loops += f.loop_closure ? 1 : 0;
  std::cout << "processed " << timing.frames() << " frames (" << rejected << " rejected): " << map.nodes.size()
            << " places, " << map.edges.size() << " edges, " << loops << " loop-closure frames\n"
            << "map: " << o.out_map << "\n";
  if (store)
    std::cout << "database: " << o.db << "\n";
  if (!o.frames_csv.empty())
    std::cout << "frames: " << o.frames_csv << "\n";
  timing.print(std::cout);
  if (!reference_ms.empty())
  {
    const double mser_ms = quantile(reference_ms, 0.5);
    std::cout << "reference: cv::MSER::detectRegions on the full " << pipeline.imageSize().width << "x" << pipeline.imageSize().height
              << " grey frame, median of " << reference_ms.size() << ": " << std::fixed << std::setprecision(2)
              << mser_ms << " ms; median frame (wall) / MSER = " << std::setprecision(3)
              << timing.medianWall() / std::max(1e-9, mser_ms) << "\n";
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  const Options options = parseArgs(argc, argv);
  try
  {
    return run(options);
  }
  catch (const std::exception& e)
  {
    std::cerr << "\ntopo_slam_offline: " << e.what() << "\n";
    return 1;
  }
}
