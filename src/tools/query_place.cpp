/**
 * @file query_place.cpp
 * @brief Asks a running topo_slam node "where am I" for one image: the N-th image of a bag topic
 * (sensor_msgs/Image, or sensor_msgs/CompressedImage decoded here) or an image file, sent to
 * <node>/query_place; prints the best place and the ranked list.
 */
#include <iomanip>
#include <iostream>
#include <string>

#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <opencv2/imgcodecs.hpp>

#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/messages.h"
#include "omni_topo_slam/tools/command_line.h"

namespace
{
using omni_topo_slam_tools::UsageError;

struct Options
{
  std::string bag;
  std::string topic = "/camera/image_raw";
  long frame = 0;
  std::string image;
  std::string node = "/topo_slam";
  int max_results = 5;
  double timeout = 30.0;
};

/// The `frame`-th image message of `topic` in the bag, as a sensor_msgs/Image (a compressed one decoded).
sensor_msgs::Image imageFromBag(const Options& o)
{
  rosbag::Bag bag(o.bag, rosbag::bagmode::Read);
  rosbag::View view(bag, rosbag::TopicQuery(o.topic));
  if (view.size() == 0)
    throw std::runtime_error("bag '" + o.bag + "' has no messages on " + o.topic);
  long i = 0;
  for (const rosbag::MessageInstance& m : view)
  {
    if (i++ != o.frame)
      continue;
    if (const auto raw = m.instantiate<sensor_msgs::Image>())
      return *raw;
    if (const auto compressed = m.instantiate<sensor_msgs::CompressedImage>())
    {
      omni_topo_slam_ros::ImageConversion converted = omni_topo_slam_ros::compressedToCv(*compressed);
      if (!converted.ok())
        throw std::runtime_error("image " + std::to_string(o.frame) + " on " + o.topic + ": " + converted.error);
      return *omni_topo_slam_ros::imageFromCv(converted.image, compressed->header);
    }
    throw std::runtime_error(o.topic + " carries " + m.getDataType() + ", not sensor_msgs/Image or CompressedImage");
  }
  throw std::runtime_error("bag '" + o.bag + "' has " + std::to_string(view.size()) + " images on " + o.topic +
                           ": no image " + std::to_string(o.frame));
}

sensor_msgs::Image imageFromFile(const std::string& path)
{
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty())
    throw std::runtime_error("cannot read the image file '" + path + "'");
  std_msgs::Header header;
  header.stamp = ros::Time(ros::WallTime::now().toSec());  // no node runs yet: wall time
  return *omni_topo_slam_ros::imageFromCv(image, header);
}

int run(const Options& o)
{
  const sensor_msgs::Image image = o.bag.empty() ? imageFromFile(o.image) : imageFromBag(o);
  const std::string service =
      (o.node.size() > 1 && o.node.back() == '/' ? o.node.substr(0, o.node.size() - 1) : o.node) + "/query_place";
  if (!ros::service::waitForService(service, ros::Duration(o.timeout)))
    throw std::runtime_error("no service " + service + " within " + std::to_string(o.timeout) +
                             " s: is the node running (--node)?");
  omni_topo_slam::QueryPlace srv;
  srv.request.image = image;
  srv.request.max_results = o.max_results;
  if (!ros::service::call(service, srv))
    throw std::runtime_error("the call to " + service + " failed");
  if (!srv.response.success)
    throw std::runtime_error(service + ": " + srv.response.message);
  const std::string what = o.bag.empty() ? "'" + o.image + "'" : "frame " + std::to_string(o.frame);
  std::cout << std::fixed << std::setprecision(3);
  if (srv.response.best_place >= 0)
    std::cout << what << ": best place " << srv.response.best_place << " (similarity " << srv.response.best_similarity
              << ")\n";
  else
    std::cout << what << ": unknown (no place reaches the join threshold; best similarity "
              << srv.response.best_similarity << ")\n";
  for (const auto& ranked : srv.response.ranked)
    std::cout << "  place " << std::setw(4) << ranked.place << "  similarity " << ranked.similarity << "  inliers "
              << ranked.num_inliers << "\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  ros::init(argc, argv, "query_place", ros::init_options::AnonymousName);
  Options o;
  omni_topo_slam_tools::CommandLine cli(
      "query_place", "(--bag FILE [--topic TOPIC] [--frame N] | --image FILE) [--node /topo_slam] [options]",
      "Asks a running topo_slam node \"where am I\" for one image: image N of a bag topic (sensor_msgs/Image,\n"
      "or sensor_msgs/CompressedImage, decoded here) or an image file (png, jpg ...). Prints the best place\n"
      "(or \"unknown\" below the node's map_join_threshold) and the ranked places. The map is not changed.");
  namespace po = omni_topo_slam_tools::po;
  cli.options().add_options()("bag", po::value(&o.bag)->value_name("FILE"), "bag holding the image")(
      "topic", po::value(&o.topic)->value_name("TOPIC")->default_value(o.topic), "image topic in the bag")(
      "frame", po::value(&o.frame)->value_name("N")->default_value(o.frame),
      "index of the image among the topic's messages")("image", po::value(&o.image)->value_name("FILE"),
                                                       "an image file instead of a bag")(
      "node", po::value(&o.node)->value_name("NAME")->default_value(o.node), "the node to ask")(
      "max-results", po::value(&o.max_results)->value_name("N")->default_value(o.max_results), "places to list")(
      "timeout", po::value(&o.timeout)->value_name("S")->default_value(o.timeout), "seconds to wait for the service");
  cli.setEpilogue(
      "Exit status: 0 when the node answered, 1 on runtime errors (no node, unusable image), 2 on usage errors.");
  return cli.run(argc, argv, [&](const po::variables_map&) {
    if (o.bag.empty() == o.image.empty())
      throw UsageError("give exactly one of --bag and --image");
    if (o.frame < 0 || o.max_results < 0 || !(o.timeout >= 0.0))
      throw UsageError("--frame, --max-results and --timeout must be >= 0");
    return run(o);
  });
}
