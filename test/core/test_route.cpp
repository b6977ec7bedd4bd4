/**
 * @file test_route.cpp
 * @brief Routes on the place graph: the fewest places, ties towards smaller ids whatever the
 * order of the edges, the traversals and length along the route, unreachable and unknown places.
 */
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "omni_topo_slam/core/route.h"

namespace omni_topo_slam
{
namespace
{
PlaceRecord place(PlaceId id, std::optional<Pose2D> pose = std::nullopt, const std::string& label = "")
{
  PlaceRecord p;
  p.id = id;
  p.pose = pose;
  p.label = label;
  return p;
}

EdgeRecord edge(PlaceId a, PlaceId b, int traversals = 1)
{
  return EdgeRecord{ std::min(a, b), std::max(a, b), traversals };
}

/// A ring 0-1-2-3-4-5-0 with a shortcut 1-4, places on a line 10 m apart, 6 unconnected.
MapSnapshot ring()
{
  MapSnapshot m;
  for (PlaceId id = 0; id <= 6; ++id)
    m.nodes.push_back(place(id, Pose2D{ 10.0 * id, 0.0, 0.0 }, id == 0 ? "dock" : id == 3 ? "kitchen" : ""));
  m.edges = { edge(0, 1, 3), edge(1, 2), edge(2, 3, 2), edge(3, 4), edge(4, 5), edge(0, 5), edge(1, 4, 5) };
  return m;
}
}  // namespace

TEST(Route, TakesTheFewestPlacesWithTheirTraversalsAndLength)
{
  const auto r = shortestRoute(ring(), 0, 4);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->places, (std::vector<PlaceId>{ 0, 1, 4 }));
  EXPECT_EQ(r->traversals, (std::vector<int>{ 0, 3, 5 }));
  ASSERT_TRUE(r->length);
  EXPECT_DOUBLE_EQ(*r->length, 10.0 + 30.0);
  // Backwards: the same places reversed.
  const auto back = shortestRoute(ring(), 4, 0);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->places, (std::vector<PlaceId>{ 4, 1, 0 }));
}

TEST(Route, TiesGoThroughSmallerIdsWhateverTheOrderOfTheEdges)
{
  // 0 to 3: 0-1-2-3 and 0-5-4-3 have three edges each; with the shortcut 1-4, 0-1-4-3 too.
  MapSnapshot m = ring();
  std::mt19937 rng(7);
  for (int shuffle = 0; shuffle < 10; ++shuffle)
  {
    std::shuffle(m.edges.begin(), m.edges.end(), rng);
    const auto r = shortestRoute(m, 0, 3);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->places, (std::vector<PlaceId>{ 0, 1, 2, 3 }));
  }
}

TEST(Route, UnknownOrUnreachablePlacesHaveNoRouteAndAPlaceIsItsOwnRoute)
{
  EXPECT_FALSE(shortestRoute(ring(), 0, 6));   // no edge reaches 6
  EXPECT_FALSE(shortestRoute(ring(), 0, 42));  // no such place
  const auto self = shortestRoute(ring(), 2, 2);
  ASSERT_TRUE(self);
  EXPECT_EQ(self->places, std::vector<PlaceId>{ 2 });
  EXPECT_EQ(*self->length, 0.0);
}

TEST(Route, TheLengthIsUnknownWhenAPlaceOnTheRouteHasNoPose)
{
  MapSnapshot m = ring();
  m.nodes[1].pose.reset();
  const auto r = shortestRoute(m, 0, 4);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->length);
}

TEST(Route, LabelsNameTheirPlaces)
{
  MapSnapshot m = ring();
  EXPECT_EQ(placesLabelled(m, "kitchen"), std::vector<PlaceId>{ 3 });
  EXPECT_TRUE(placesLabelled(m, "garage").empty());
  m.nodes[5].label = "kitchen";
  EXPECT_EQ(placesLabelled(m, "kitchen"), (std::vector<PlaceId>{ 3, 5 }));
}

}  // namespace omni_topo_slam
