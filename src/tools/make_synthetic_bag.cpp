/**
 * @file make_synthetic_bag.cpp
 * @brief Writes a deterministic synthetic omnidirectional sequence with ground truth to a rosbag
 * (no ROS master needed): 360-degree panoramas on /camera/image_raw (sensor_msgs/Image, bgr8),
 * the true pose on /ground_truth/odom (nav_msgs/Odometry, map -> base_link) and on /tf, the
 * camera mounting on /tf_static, plus a ground-truth CSV `frame,stamp_sec,x,y,yaw,lap` and
 * optionally one PNG per frame. See include/omni_topo_slam/core/synth/ for the worlds, the
 * camera model and the trajectory.
 *
 * Exit codes: 0 success, 2 usage error (bad or missing argument, unwritable output), 1 failure
 * while generating or writing.
 */
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/make_shared.hpp>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <opencv2/imgcodecs.hpp>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include "omni_topo_slam/core/eval/ground_truth.h"
#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/core/synth/synthetic_sequence.h"

namespace fs = std::filesystem;
using omni_topo_slam::GroundTruthFrame;
using omni_topo_slam::Pose2D;
using omni_topo_slam::synth::SyntheticSequence;
using omni_topo_slam::synth::SynthOptions;

namespace
{
constexpr int kExitRuntime = 1;
constexpr int kExitUsage = 2;

const char* const kImageTopic = "/camera/image_raw";
const char* const kOdomTopic = "/ground_truth/odom";
const char* const kTfTopic = "/tf";
const char* const kTfStaticTopic = "/tf_static";
const char* const kMapFrame = "map";
const char* const kBaseFrame = "base_link";
const char* const kCameraFrame = "camera";

/** A problem with the command line: reported with a hint to --help, exit code 2. */
struct UsageError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

struct Args
{
  SynthOptions synth;
  std::string out;
  std::string png_dir;
  std::string gt_csv;
  std::string compression = "none";
  bool help = false;
};

std::string worldList()
{
  std::string s;
  for (const std::string& n : omni_topo_slam::synth::worldNames())
    s += (s.empty() ? "" : "|") + n;
  return s;
}

void printUsage(std::ostream& os)
{
  const SynthOptions d;
  os << "Usage: make_synthetic_bag --out FILE.bag [options]\n"
        "\n"
        "Renders a deterministic synthetic sequence of 360-degree panoramas with ground truth\n"
        "and writes it to a rosbag (no ROS master needed).\n"
        "\n"
        "Options:\n"
        "  --world "
     << worldList() << "   world to drive through (default " << d.world << ")\n"
     << "  --seed N               details, walkers, noise and later laps' lighting (default " << d.seed
     << ")\n"
        "  --laps N               laps of the route; every 3rd lap (2, 5, ...) is driven in reverse\n"
        "                         (default "
     << d.laps
     << ")\n"
        "  --width W              panorama width in px, even (default "
     << d.width << ")\n"
     << "  --height H             panorama height in px (default " << d.height << ")\n"
     << "  --frames N             write at most N frames, 0 = all (default 0)\n"
        "  --rate HZ              frame rate (default "
     << d.rate_hz
     << ")\n"
        "  --noise SIGMA          sensor noise in grey levels (default "
     << d.noise_sigma
     << ")\n"
        "  --no-occluders         no walking people\n"
        "  --textures DIR         folder of photographs (default: the world's own, from the Debian\n"
        "                         package mate-backgrounds for campus and corridors, from\n"
        "                         lomiri-wallpapers-16.04 for museum)\n"
        "  --out FILE.bag         the bag to write (required)\n"
        "  --gt-csv FILE.csv      ground truth CSV (default: <bag stem>_groundtruth.csv beside the bag)\n"
        "  --png-dir DIR          also write every frame as DIR/frame_%06d.png\n"
        "  --compression none|lz4|bz2   bag chunk compression (default none:\n"
        "                         the sensor noise leaves little to compress)\n"
        "  --help                 this text\n"
        "\n"
        "Topics: /camera/image_raw (sensor_msgs/Image, bgr8, frame_id camera, seq = frame index),\n"
        "/ground_truth/odom (nav_msgs/Odometry, map -> base_link), /tf (map -> base_link),\n"
        "/tf_static (base_link -> camera). Message time = header stamp; frame 0 is stamped\n"
        "1290000000.0 s. Ground truth CSV columns: frame,stamp_sec,x,y,yaw,lap.\n"
        "Exit codes: 0 ok, 2 usage error, 1 runtime error.\n";
}

long long parseInteger(const std::string& flag, const std::string& text)
{
  std::size_t used = 0;
  long long v = 0;
  try
  {
    v = std::stoll(text, &used);
  }
  catch (const std::exception&)
  {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw UsageError(flag + " expects an integer, got '" + text + "'");
  return v;
}

double parseNumber(const std::string& flag, const std::string& text)
{
  std::size_t used = 0;
  double v = 0.0;
  try
  {
    v = std::stod(text, &used);
  }
  catch (const std::exception&)
  {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw UsageError(flag + " expects a number, got '" + text + "'");
  return v;
}

Args parseArgs(int argc, char** argv)
{
  Args a;
  for (int i = 1; i < argc; ++i)
  {
    std::string flag = argv[i];
    std::string value;
    bool has_value = false;
    const std::size_t eq = flag.find('=');
    if (flag.rfind("--", 0) == 0 && eq != std::string::npos)
    {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
      has_value = true;
    }
    auto next = [&]() -> std::string {
      if (has_value)
        return value;
      if (i + 1 >= argc)
        throw UsageError(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--help" || flag == "-h")
      a.help = true;
    else if (flag == "--world")
      a.synth.world = next();
    else if (flag == "--seed")
    {
      const long long s = parseInteger(flag, next());
      if (s < 0)
        throw UsageError("--seed must be >= 0");
      a.synth.seed = static_cast<std::uint64_t>(s);
    }
    else if (flag == "--laps")
      a.synth.laps = static_cast<int>(parseInteger(flag, next()));
    else if (flag == "--width")
      a.synth.width = static_cast<int>(parseInteger(flag, next()));
    else if (flag == "--height")
      a.synth.height = static_cast<int>(parseInteger(flag, next()));
    else if (flag == "--frames")
      a.synth.max_frames = parseInteger(flag, next());
    else if (flag == "--rate")
      a.synth.rate_hz = parseNumber(flag, next());
    else if (flag == "--noise")
      a.synth.noise_sigma = parseNumber(flag, next());
    else if (flag == "--no-occluders")
      a.synth.occluders = false;
    else if (flag == "--textures")
      a.synth.texture_dir = next();
    else if (flag == "--out")
      a.out = next();
    else if (flag == "--gt-csv")
      a.gt_csv = next();
    else if (flag == "--png-dir")
      a.png_dir = next();
    else if (flag == "--compression")
      a.compression = next();
    else
      throw UsageError("unknown argument '" + std::string(argv[i]) + "'");
  }
  if (a.help)
    return a;
  if (a.out.empty())
    throw UsageError("--out FILE.bag is required");
  if (a.synth.width <= 0 || a.synth.height <= 0)
    throw UsageError("--width and --height must be positive (got " + std::to_string(a.synth.width) + "x" +
                     std::to_string(a.synth.height) + ")");
  if (a.synth.max_frames < 0)
    throw UsageError("--frames must be >= 0 (0 = all)");
  if (a.compression != "none" && a.compression != "lz4" && a.compression != "bz2")
    throw UsageError("--compression must be none, lz4 or bz2 (got '" + a.compression + "')");
  try
  {
    a.synth.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw UsageError(e.what());
  }
  if (a.gt_csv.empty())
  {
    const fs::path bag(a.out);
    a.gt_csv = (bag.parent_path() / (bag.stem().string() + "_groundtruth.csv")).string();
  }
  return a;
}

geometry_msgs::Quaternion yawQuaternion(double yaw)
{
  geometry_msgs::Quaternion q;
  q.x = 0.0;
  q.y = 0.0;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}

geometry_msgs::TransformStamped poseTransform(const GroundTruthFrame& f)
{
  geometry_msgs::TransformStamped t;
  t.header.seq = static_cast<std::uint32_t>(f.frame);
  t.header.stamp = ros::Time(f.stamp);
  t.header.frame_id = kMapFrame;
  t.child_frame_id = kBaseFrame;
  t.transform.translation.x = f.pose.x;
  t.transform.translation.y = f.pose.y;
  t.transform.translation.z = 0.0;
  t.transform.rotation = yawQuaternion(f.pose.yaw);
  return t;
}

/// The odometry message of frame i, with the velocity (in base_link) from the neighbouring frame.
nav_msgs::Odometry odometry(const std::vector<GroundTruthFrame>& gt, std::size_t i)
{
  const GroundTruthFrame& f = gt[i];
  nav_msgs::Odometry o;
  o.header.seq = static_cast<std::uint32_t>(f.frame);
  o.header.stamp = ros::Time(f.stamp);
  o.header.frame_id = kMapFrame;
  o.child_frame_id = kBaseFrame;
  o.pose.pose.position.x = f.pose.x;
  o.pose.pose.position.y = f.pose.y;
  o.pose.pose.orientation = yawQuaternion(f.pose.yaw);
  if (gt.size() > 1)
  {
    const std::size_t a = i + 1 < gt.size() ? i : i - 1;
    const GroundTruthFrame& p = gt[a];
    const GroundTruthFrame& q = gt[a + 1];
    const double dt = q.stamp - p.stamp;
    if (dt > 0.0)
    {
      const double dx = q.pose.x - p.pose.x;
      const double dy = q.pose.y - p.pose.y;
      const double c = std::cos(f.pose.yaw);
      const double s = std::sin(f.pose.yaw);
      o.twist.twist.linear.x = (c * dx + s * dy) / dt;
      o.twist.twist.linear.y = (-s * dx + c * dy) / dt;
      o.twist.twist.angular.z = std::remainder(q.pose.yaw - p.pose.yaw, 2.0 * M_PI) / dt;
    }
  }
  return o;
}

sensor_msgs::Image imageMessage(const cv::Mat& bgr, const GroundTruthFrame& f)
{
  sensor_msgs::Image m;
  m.header.seq = static_cast<std::uint32_t>(f.frame);
  m.header.stamp = ros::Time(f.stamp);
  m.header.frame_id = kCameraFrame;
  m.height = static_cast<std::uint32_t>(bgr.rows);
  m.width = static_cast<std::uint32_t>(bgr.cols);
  m.encoding = "bgr8";
  m.is_bigendian = 0;
  m.step = static_cast<std::uint32_t>(bgr.cols * 3);
  const cv::Mat c = bgr.isContinuous() ? bgr : bgr.clone();
  m.data.assign(c.datastart, c.dataend);
  return m;
}

std::string formatDuration(double seconds)
{
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%ld:%02ld", s / 60, s % 60);
  return buf;
}

/// Prepares the outputs before any rendering, so a bad path fails in a second, not an hour.
void checkOutputs(const Args& a)
{
  auto checkParent = [](const std::string& flag, const std::string& file) {
    const fs::path parent = fs::path(file).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
      throw UsageError("cannot write " + flag + " '" + file + "': folder '" + parent.string() +
                       "' does not exist");
  };
  checkParent("--out", a.out);
  checkParent("--gt-csv", a.gt_csv);
  if (!a.png_dir.empty())
  {
    std::error_code ec;
    fs::create_directories(a.png_dir, ec);
    if (ec || !fs::is_directory(a.png_dir))
      throw UsageError("cannot create --png-dir '" + a.png_dir + "': " + ec.message());
  }
}

int run(const Args& a)
{
  checkOutputs(a);
  rosbag::Bag bag;
  try
  {
    bag.open(a.out, rosbag::bagmode::Write);
  }
  catch (const rosbag::BagException& e)
  {
    throw UsageError("cannot write --out '" + a.out + "': " + e.what());
  }
  if (a.compression == "lz4")
    bag.setCompression(rosbag::compression::LZ4);
  else if (a.compression == "bz2")
    bag.setCompression(rosbag::compression::BZ2);

  const auto t0 = std::chrono::steady_clock::now();
  std::cerr << "make_synthetic_bag: building world '" << a.synth.world << "' (seed " << a.synth.seed << ", "
            << a.synth.width << "x" << a.synth.height << ")..." << std::endl;
  std::unique_ptr<SyntheticSequence> seq;
  try
  {
    seq = std::make_unique<SyntheticSequence>(a.synth);
  }
  catch (const std::invalid_argument& e)
  {
    bag.close();
    std::error_code ec;
    fs::remove(a.out, ec);
    throw UsageError(e.what());
  }
  const std::vector<GroundTruthFrame> gt = seq->groundTruth();
  std::cerr << "make_synthetic_bag: " << gt.size() << " frames, " << a.synth.laps << " laps of "
            << std::lround(seq->world().route.length()) << " m" << std::endl;

  // The camera on the robot's vertical axis, camera_height above base_link, looking forward.
  if (!gt.empty())
  {
    geometry_msgs::TransformStamped mount;
    mount.header.stamp = ros::Time(gt.front().stamp);
    mount.header.frame_id = kBaseFrame;
    mount.child_frame_id = kCameraFrame;
    mount.transform.translation.z = seq->world().camera_height;
    mount.transform.rotation = yawQuaternion(0.0);
    tf2_msgs::TFMessage stat;
    stat.transforms.push_back(mount);
    // A latched connection, as `rosbag record` stores one (players re-latch it); a custom
    // header must carry the message type fields itself.
    auto header = boost::make_shared<ros::M_string>();
    (*header)["callerid"] = "/make_synthetic_bag";
    (*header)["latching"] = "1";
    (*header)["type"] = ros::message_traits::datatype(stat);
    (*header)["md5sum"] = ros::message_traits::md5sum(stat);
    (*header)["message_definition"] = ros::message_traits::definition(stat);
    bag.write(kTfStaticTopic, mount.header.stamp, stat, header);
  }

  omni_topo_slam::ProgressBar progress(gt.size(), true);
  for (std::size_t i = 0; i < gt.size(); ++i)
  {
    const GroundTruthFrame& f = gt[i];
    const ros::Time stamp(f.stamp);
    const cv::Mat img = seq->renderFrame(i);
    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(poseTransform(f));
    bag.write(kTfTopic, stamp, tf);
    bag.write(kOdomTopic, stamp, odometry(gt, i));
    bag.write(kImageTopic, stamp, imageMessage(img, f));
    if (!a.png_dir.empty())
    {
      char name[32];
      std::snprintf(name, sizeof(name), "frame_%06zu.png", i);
      const std::string path = (fs::path(a.png_dir) / name).string();
      if (!cv::imwrite(path, img))
        throw std::runtime_error("cannot write '" + path + "'");
    }
    progress.update(i + 1, "frames");
  }
  progress.finish();
  bag.close();
  omni_topo_slam::writeGroundTruthCsv(gt, a.gt_csv);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << "make_synthetic_bag: wrote " << a.out << " (" << gt.size() << " frames, "
            << formatDuration(gt.size() / a.synth.rate_hz) << " of data) and " << a.gt_csv;
  if (!a.png_dir.empty())
    std::cerr << " and PNGs in " << a.png_dir;
  std::cerr << " in " << formatDuration(total) << std::endl;
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  Args args;
  try
  {
    args = parseArgs(argc, argv);
    if (args.help)
    {
      printUsage(std::cout);
      return 0;
    }
    return run(args);
  }
  catch (const UsageError& e)
  {
    std::cerr << "make_synthetic_bag: error: " << e.what() << "\n(see make_synthetic_bag --help)"
              << std::endl;
    return kExitUsage;
  }
  catch (const std::exception& e)
  {
    std::cerr << "\nmake_synthetic_bag: failed: " << e.what() << std::endl;
    return kExitRuntime;
  }
}
