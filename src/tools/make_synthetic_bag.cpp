/**
 * @file make_synthetic_bag.cpp
 * @brief Writes a deterministic synthetic omnidirectional sequence with ground truth to a rosbag
 * (no ROS master needed): 360-degree panoramas on /camera/image_raw (sensor_msgs/Image, bgr8),
 * the true pose on /ground_truth/odom (nav_msgs/Odometry, map -> base_link) and on /tf, the
 * camera mounting on /tf_static, plus a ground-truth CSV `frame,stamp_sec,x,y,yaw,lap` and
 * optionally one PNG per frame. See include/omni_topo_slam/synth/ for the worlds, the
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

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>
#include <boost/make_shared.hpp>
#include <opencv2/imgcodecs.hpp>

#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"
#include "omni_topo_slam/tools/command_line.h"

namespace fs = std::filesystem;
using omni_topo_slam::GroundTruthFrame;
using omni_topo_slam::Pose2D;
using omni_topo_slam::synth::SyntheticSequence;
using omni_topo_slam::synth::SynthOptions;

namespace
{
const char* const kImageTopic = "/camera/image_raw";
const char* const kOdomTopic = "/ground_truth/odom";
const char* const kTfTopic = "/tf";
const char* const kTfStaticTopic = "/tf_static";
const char* const kMapFrame = "map";
const char* const kBaseFrame = "base_link";
const char* const kCameraFrame = "camera";

using omni_topo_slam_tools::UsageError;

struct Args
{
  SynthOptions synth;
  std::string out;
  std::string png_dir;
  std::string gt_csv;
  std::string compression = "none";
  long long seed = 0;  ///< read signed, so that a negative seed is refused instead of wrapped
};

std::string worldList()
{
  std::string s;
  for (const std::string& n : omni_topo_slam::synth::worldNames())
    s += (s.empty() ? "" : "|") + n;
  return s;
}

/// Declares every option on `cli`, bound to `a`.
void declareOptions(omni_topo_slam_tools::CommandLine& cli, Args& a)
{
  namespace po = omni_topo_slam_tools::po;
  const SynthOptions d;
  cli.options().add_options()("world", po::value(&a.synth.world)->value_name(worldList())->default_value(d.world),
                              "world to drive through")(
      "seed", po::value(&a.seed)->value_name("N")->default_value(static_cast<long long>(d.seed)),
      "details, walkers, noise and later laps' lighting")(
      "laps", po::value(&a.synth.laps)->value_name("N")->default_value(d.laps),
      "laps of the route; every 3rd lap (2, 5, ...) is driven in reverse")(
      "width", po::value(&a.synth.width)->value_name("W")->default_value(d.width), "panorama width in px, even")(
      "height", po::value(&a.synth.height)->value_name("H")->default_value(d.height), "panorama height in px")(
      "frames", po::value(&a.synth.max_frames)->value_name("N")->default_value(0), "write at most N frames, 0 = all")(
      "rate", po::value(&a.synth.rate_hz)->value_name("HZ")->default_value(d.rate_hz),
      "frame rate")("noise", po::value(&a.synth.noise_sigma)->value_name("SIGMA")->default_value(d.noise_sigma),
                    "sensor noise in grey levels")("no-occluders", "no walking people")(
      "textures", po::value(&a.synth.texture_dir)->value_name("DIR"),
      "folder of photographs (default: the world's own, from the Debian package mate-backgrounds for campus and "
      "corridors, from lomiri-wallpapers-16.04 for museum)")("out", po::value(&a.out)->value_name("FILE.bag"),
                                                             "the bag to write (required)")(
      "gt-csv", po::value(&a.gt_csv)->value_name("FILE.csv"),
      "ground truth CSV (default: <bag stem>_groundtruth.csv beside the bag)")(
      "png-dir", po::value(&a.png_dir)->value_name("DIR"), "also write every frame as DIR/frame_%06d.png")(
      "compression", po::value(&a.compression)->value_name("none|lz4|bz2")->default_value(a.compression),
      "bag chunk compression (none: the sensor noise leaves little to compress)");
}

/// Checks the parsed values; @throws UsageError.
void checkArgs(Args& a, const omni_topo_slam_tools::po::variables_map& vm)
{
  if (vm.count("no-occluders"))
    a.synth.occluders = false;
  if (a.seed < 0)
    throw UsageError("--seed must be >= 0");
  a.synth.seed = static_cast<std::uint64_t>(a.seed);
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
      throw UsageError("cannot write " + flag + " '" + file + "': folder '" + parent.string() + "' does not exist");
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
  omni_topo_slam_tools::CommandLine cli(
      "make_synthetic_bag", "--out FILE.bag [options]",
      "Renders a deterministic synthetic sequence of 360-degree panoramas with ground truth and writes it to\n"
      "a rosbag (no ROS master needed).");
  declareOptions(cli, args);
  cli.setEpilogue(
      "Topics: /camera/image_raw (sensor_msgs/Image, bgr8, frame_id camera, seq = frame index),\n"
      "/ground_truth/odom (nav_msgs/Odometry, map -> base_link), /tf (map -> base_link),\n"
      "/tf_static (base_link -> camera). Message time = header stamp; frame 0 is stamped\n"
      "1290000000.0 s. Ground truth CSV columns: frame,stamp_sec,x,y,yaw,lap.\n"
      "Exit status: 0 on success, 1 on runtime errors, 2 on usage errors.");
  return cli.run(argc, argv, [&](const omni_topo_slam_tools::po::variables_map& vm) {
    checkArgs(args, vm);
    return run(args);
  });
}
