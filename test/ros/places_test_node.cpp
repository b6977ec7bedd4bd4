// Places you can see and walk (run by places.test; the test starts the nodes): every place has a
// JPEG picture of its representative, in the database (so after a restart and in a saved copy)
// or in memory without one, served by ~get_place_image by id or label; ~get_route gives the
// fewest places between two places or labels along the edges the robot drove.
#include <cmath>
#include <csignal>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../support/raw_sql.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::test_support::rawSql;

namespace
{
constexpr const char* kImageTopic = "/places_test/image";
constexpr unsigned kFirstSeed = 801;

void stop(NodeProcess& node, const std::string& log)
{
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}

omni_topo_slam::GetPlaceImage::Response placeImage(NodeProcess& node, int place, const std::string& label = "")
{
  omni_topo_slam::GetPlaceImage srv;
  srv.request.place = place;
  srv.request.label = label;
  call(node.service("get_place_image"), srv);
  return srv.response;
}

omni_topo_slam::GetRoute::Response route(NodeProcess& node, int from, int to, const std::string& from_label = "",
                                         const std::string& to_label = "")
{
  omni_topo_slam::GetRoute srv;
  srv.request.from_place = from;
  srv.request.to_place = to;
  srv.request.from_label = from_label;
  srv.request.to_label = to_label;
  call(node.service("get_route"), srv);
  return srv.response;
}

void label(NodeProcess& node, int place, const std::string& text)
{
  omni_topo_slam::SetLabel srv;
  srv.request.place = place;
  srv.request.label = text;
  ASSERT_TRUE(call(node.service("set_label"), srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
}

omni_topo_slam::TopologicalMap getMap(NodeProcess& node)
{
  omni_topo_slam::GetMap srv;
  call(node.service("get_map"), srv);
  return srv.response.map;
}

std::vector<int> placesOf(const omni_topo_slam::GetRoute::Response& r)
{
  std::vector<int> ids;
  for (const auto& s : r.steps)
    ids.push_back(s.place);
  return ids;
}

/// Mean absolute difference (grey levels) between a decoded picture and the scene it shows.
double pictureError(const std::vector<unsigned char>& jpeg, unsigned seed, cv::Size& size)
{
  const cv::Mat picture = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  size = picture.size();
  if (picture.empty())
    return 1e9;
  cv::Mat scene;
  cv::resize(sceneImage(512, 155, seed), scene, picture.size(), 0, 0, cv::INTER_AREA);
  return cv::mean(cv::abs(picture - scene))[0];
}
}  // namespace

TEST(PlaceImages, EveryPlaceShowsItsRepresentativeFromTheDatabaseAfterARestartAndInACopy)
{
  TempDir home("ros_home");
  const std::string db = home.file("omni_topo_slam/map.db");
  const int width = omni_topo_slam::Params{}.runtime.thumbnail_width;
  std::vector<std::vector<unsigned char>> pictures;
  omni_topo_slam::TopologicalMap map;
  {
    NodeProcess node("places_db", kImageTopic, {}, home.file("db.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("db.log"));
    ASSERT_EQ(
        playScenes("/places_db", kImageTopic, { kFirstSeed, kFirstSeed + 1, kFirstSeed + 2, kFirstSeed + 3 }, 0).size(),
        4u);
    map = getMap(node);
    ASSERT_EQ(map.places.size(), 4u) << "four unrelated scenes should make four places";
    for (const auto& place : map.places)
    {
      const auto r = placeImage(node, place.id);
      ASSERT_TRUE(r.success) << r.message;
      EXPECT_EQ(r.place, place.id);
      EXPECT_EQ(r.representative, place.representative);
      EXPECT_EQ(r.image.format, "jpeg");
      EXPECT_EQ(r.image.header.stamp, place.representative_stamp);
      cv::Size size;
      // The frame index is the scene's position in the stream. JPEG blurs the noisy scene by
      // some 15 grey levels; another scene differs by several times that.
      const unsigned seed = kFirstSeed + static_cast<unsigned>(place.representative);
      const double own = pictureError(r.image.data, seed, size);
      EXPECT_LT(own, 25.0) << "place " << place.id;
      EXPECT_LT(own, 0.5 * pictureError(r.image.data, seed + 1000, size)) << "place " << place.id;
      EXPECT_EQ(size, cv::Size(width, static_cast<int>(std::lround(155.0 * width / 512))));
      pictures.push_back(r.image.data);
    }
    omni_topo_slam::SaveMap save;
    save.request.path = "copy.db";
    ASSERT_TRUE(call(node.service("save_map"), save));
    ASSERT_TRUE(save.response.success) << save.response.message;
    stop(node, home.file("db.log"));
  }
  const std::string in_database =
      "SELECT COUNT(*) FROM places JOIN thumbnails ON thumbnails.frame = places.representative";
  EXPECT_EQ(rawSql(db, in_database).at(0).at(0), "4");
  EXPECT_EQ(rawSql(home.file("omni_topo_slam/copy.db"), in_database).at(0).at(0), "4");
  {
    NodeProcess node("places_again", kImageTopic, {}, home.file("again.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("again.log"));
    for (std::size_t k = 0; k < map.places.size(); ++k)
    {
      const auto r = placeImage(node, map.places[k].id);
      ASSERT_TRUE(r.success) << r.message;
      EXPECT_EQ(r.image.data, pictures[k]) << "place " << map.places[k].id;
    }
    // A map loaded read-only brings its pictures along.
    omni_topo_slam::LoadMap load;
    load.request.path = "copy.db";
    load.request.read_only = true;
    ASSERT_TRUE(call(node.service("load_map"), load));
    ASSERT_TRUE(load.response.success) << load.response.message;
    EXPECT_EQ(placeImage(node, map.places[2].id).image.data, pictures[2]);
    stop(node, home.file("again.log"));
  }
}

TEST(PlaceImages, WithoutADatabaseByLabelAndWithClearRefusals)
{
  TempDir home("ros_home");
  NodeProcess node("places_memory", kImageTopic, { "database:=" }, home.file("memory.log"), home.path());
  ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("memory.log"));
  ASSERT_EQ(playScenes("/places_memory", kImageTopic, { kFirstSeed + 10, kFirstSeed + 11, kFirstSeed + 12 }, 0).size(),
            3u);
  label(node, 1, "kitchen");
  const auto by_label = placeImage(node, -1, "kitchen");
  ASSERT_TRUE(by_label.success) << by_label.message;
  EXPECT_EQ(by_label.place, 1);
  EXPECT_EQ(by_label.label, "kitchen");
  cv::Size size;
  const double own = pictureError(by_label.image.data, kFirstSeed + 11, size);
  EXPECT_LT(own, 25.0);
  EXPECT_LT(own, 0.5 * pictureError(by_label.image.data, kFirstSeed + 10, size));

  const auto unknown = placeImage(node, -1, "garage");
  EXPECT_FALSE(unknown.success);
  EXPECT_NE(unknown.message.find("no place is labelled 'garage'"), std::string::npos) << unknown.message;
  EXPECT_FALSE(placeImage(node, 99).success);
  label(node, 2, "kitchen");
  const auto ambiguous = placeImage(node, -1, "kitchen");
  EXPECT_FALSE(ambiguous.success);
  EXPECT_NE(ambiguous.message.find("names places 1, 2"), std::string::npos) << ambiguous.message;
  stop(node, home.file("memory.log"));
}

TEST(Routes, TheFewestPlacesBetweenTwoPlacesOrLabelsAlongDrivenEdges)
{
  TempDir home("ros_home");
  NodeProcess node("places_route", kImageTopic, { "database:=" }, home.file("route.log"), home.path());
  ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("route.log"));
  // Five scenes in a row: a chain of places 0-1-2-3-4.
  std::vector<unsigned> seeds;
  for (unsigned k = 0; k < 5; ++k)
    seeds.push_back(kFirstSeed + 20 + k);
  ASSERT_EQ(playScenes("/places_route", kImageTopic, seeds, 0).size(), 5u);
  ASSERT_EQ(getMap(node).places.size(), 5u);
  label(node, 0, "dock");
  label(node, 4, "kitchen");
  auto r = route(node, -1, -1, "dock", "kitchen");
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(placesOf(r), (std::vector<int>{ 0, 1, 2, 3, 4 }));
  EXPECT_EQ(r.steps.front().label, "dock");
  EXPECT_EQ(r.steps.back().label, "kitchen");
  EXPECT_EQ(r.steps.front().traversals, 0);
  EXPECT_EQ(r.steps[1].traversals, 1);
  EXPECT_FALSE(r.steps[2].has_pose);  // no tf here
  EXPECT_TRUE(std::isnan(r.length));

  // Back at the dock: the first scene again, twice (a jump to a place that is not a neighbour
  // waits for loop_consistency frames in a row), closes the loop; the place the first of them
  // opened duplicates the dock and is absorbed, and the kitchen is one edge away.
  const auto back = playScenes("/places_route", kImageTopic, { seeds[0], seeds[0] }, 5, 200.0);
  ASSERT_EQ(back.size(), 2u);
  ASSERT_EQ(back[1].place, 0) << "the revisit did not close the loop";
  ASSERT_EQ(getMap(node).places.size(), 5u) << "the duplicate of the dock stayed";
  r = route(node, -1, -1, "dock", "kitchen");
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(placesOf(r), (std::vector<int>{ 0, 4 }));
  // By id, and mixed.
  r = route(node, 1, 3);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(placesOf(r), (std::vector<int>{ 1, 2, 3 }));
  r = route(node, 3, -1, "", "dock");
  ASSERT_TRUE(r.success);
  EXPECT_EQ(placesOf(r), (std::vector<int>{ 3, 4, 0 }));

  const auto bad_goal = route(node, 0, 42);
  EXPECT_FALSE(bad_goal.success);
  EXPECT_NE(bad_goal.message.find("goal: no place 42"), std::string::npos) << bad_goal.message;
  const auto bad_start = route(node, -1, 0, "garage");
  EXPECT_FALSE(bad_start.success);
  EXPECT_NE(bad_start.message.find("start: no place is labelled 'garage'"), std::string::npos) << bad_start.message;
  stop(node, home.file("route.log"));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "places_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
