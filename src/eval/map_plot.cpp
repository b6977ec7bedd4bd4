#include "omni_topo_slam/eval/map_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/storage/atomic_file.h"

namespace omni_topo_slam
{
namespace
{
// Layout (px).
constexpr int kMargin = 40;
constexpr int kTitleHeight = 50;
constexpr int kScaleBarHeight = 60;
constexpr int kLegendWidth = 380;
constexpr int kLineHeight = 24;
constexpr int kMaxLabelledPlaces = 120;  ///< beyond this, ids would be unreadable clutter

// Drawing.
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTitleScale = 0.8;
constexpr double kTextScale = 0.5;
constexpr double kLabelScale = 0.35;
constexpr int kRouteThickness = 2;
constexpr int kEdgeThickness = 2;
constexpr int kLoopEdgeThickness = 3;
constexpr double kEdgeOpacity = 0.6;
constexpr int kMemberDot = 2;
constexpr int kCrossHalf = 3;
constexpr int kDashLength = 10;
constexpr double kScaleBarFraction = 0.2;  ///< target scale-bar length as a fraction of the plot
constexpr double kGoldenRatioConjugate = 0.618033988749895;
constexpr double kMemberFade = 0.45;  ///< how much member dots are blended towards white

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kRouteGrey(185, 185, 185);
const cv::Scalar kEdgeColour(90, 90, 90);
const cv::Scalar kLoopColour(0, 140, 255);   // orange
const cv::Scalar kFalseColour(30, 30, 220);  // red
const cv::Scalar kTextColour(30, 30, 30);
const cv::Scalar kGridColour(225, 225, 225);

/// A distinct, stable colour per place id: hues spaced by the golden angle.
cv::Scalar placeColour(PlaceId id)
{
  constexpr double kHueRange = 180.0;  // OpenCV's 8-bit hue
  constexpr int kSaturation = 210;
  constexpr int kValue = 205;
  const double hue = std::fmod(static_cast<double>(id) * kGoldenRatioConjugate, 1.0) * kHueRange;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, kSaturation, kValue));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

cv::Scalar fade(const cv::Scalar& colour, double amount)
{
  return colour * (1.0 - amount) + kWhite * amount;
}

void putText(cv::Mat& image, const std::string& text, cv::Point origin, double scale,
             const cv::Scalar& colour = kTextColour, int thickness = 1)
{
  cv::putText(image, text, origin, kFont, scale, colour, thickness, cv::LINE_AA);
}

/// Draws a line in cv::line's fixed-point mode so sub-pixel positions stay smooth.
void smoothLine(cv::Mat& image, const cv::Point2d& a, const cv::Point2d& b, const cv::Scalar& colour, int thickness)
{
  constexpr int kShift = 4;  // fractional bits
  constexpr double kOne = 1 << kShift;
  cv::line(image, cv::Point(cvRound(a.x * kOne), cvRound(a.y * kOne)),
           cv::Point(cvRound(b.x * kOne), cvRound(b.y * kOne)), colour, thickness, cv::LINE_AA, kShift);
}

void dashedLine(cv::Mat& image, cv::Point2d a, cv::Point2d b, const cv::Scalar& colour, int thickness)
{
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const int dashes = std::max(1, static_cast<int>(length / kDashLength));
  for (int i = 0; i < dashes; i += 2)
  {
    const cv::Point2d from = a + (b - a) * (static_cast<double>(i) / dashes);
    const cv::Point2d to = a + (b - a) * (std::min(i + 1.0, static_cast<double>(dashes)) / dashes);
    smoothLine(image, from, to, colour, thickness);
  }
}

/// The "nice" length (1, 2 or 5 times a power of ten) nearest below `target`.
double niceLength(double target)
{
  const double power = std::pow(10.0, std::floor(std::log10(target)));
  for (const double step : { 5.0, 2.0, 1.0 })
    if (step * power <= target)
      return step * power;
  return power;
}

std::string formatMetres(double metres)
{
  char buffer[32];
  if (metres >= 1.0)
    std::snprintf(buffer, sizeof(buffer), "%g m", metres);
  else
    std::snprintf(buffer, sizeof(buffer), "%g cm", metres * 100.0);
  return buffer;
}

/// A figure for a legend, printed with `format`; "-" when undefined, "any" for +infinity.
std::string formatValue(double value, const char* format)
{
  if (!std::isfinite(value))
    return value > 0 ? "any" : "-";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

/** World metres to image pixels: uniform scale, y up, the route centred in the plot area. */
class WorldToImage
{
public:
  WorldToImage(const cv::Rect2d& world, const cv::Rect& area)
  {
    const double w = std::max(world.width, 1e-6);
    const double h = std::max(world.height, 1e-6);
    scale_ = std::min(area.width / w, area.height / h);
    offset_.x = area.x + (area.width - world.width * scale_) / 2.0 - world.x * scale_;
    offset_.y = area.y + (area.height + world.height * scale_) / 2.0 + world.y * scale_;
  }
  cv::Point2d operator()(const cv::Point2d& p) const { return { offset_.x + p.x * scale_, offset_.y - p.y * scale_ }; }
  double scale() const { return scale_; }

private:
  double scale_ = 1.0;
  cv::Point2d offset_;
};

}  // namespace

void MapPlotOptions::validate() const
{
  if (plot_width <= 0)
    throw std::invalid_argument("plot_width must be > 0 px, got " + std::to_string(plot_width));
  if (plot_height <= 0)
    throw std::invalid_argument("plot_height must be > 0 px, got " + std::to_string(plot_height));
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("radius must be a finite number > 0 m, got " + std::to_string(radius));
}

cv::Mat drawMapOverTrajectory(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth,
                              const MapPlotOptions& options)
{
  options.validate();

  // Where every frame was: the ground truth first, else the pose the map recorded.
  std::map<FrameIndex, cv::Point2d> position;
  for (const FrameRecord& record : map.frames)
    if (record.pose)
      position[record.frame] = { record.pose->x, record.pose->y };
  for (const GroundTruthFrame& f : truth)
    position[f.frame] = { f.pose.x, f.pose.y };

  // Places at their members' mean position (the place's own pose if no member is known).
  std::map<PlaceId, cv::Point2d> centre;
  std::map<PlaceId, std::vector<cv::Point2d>> member_points;
  for (const PlaceRecord& node : map.nodes)
  {
    std::vector<cv::Point2d>& points = member_points[node.id];
    for (FrameIndex m : node.members)
    {
      const auto p = position.find(m);
      if (p != position.end())
        points.push_back(p->second);
    }
    if (!points.empty())
    {
      cv::Point2d sum(0.0, 0.0);
      for (const cv::Point2d& p : points)
        sum += p;
      centre[node.id] = sum * (1.0 / static_cast<double>(points.size()));
    }
    else if (node.pose)
    {
      centre[node.id] = { node.pose->x, node.pose->y };
    }
  }

  // The world rectangle to show: every known position, padded by R.
  cv::Rect2d world;
  {
    bool any = false;
    double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
    auto extend = [&](const cv::Point2d& p) {
      min_x = any ? std::min(min_x, p.x) : p.x;
      max_x = any ? std::max(max_x, p.x) : p.x;
      min_y = any ? std::min(min_y, p.y) : p.y;
      max_y = any ? std::max(max_y, p.y) : p.y;
      any = true;
    };
    for (const auto& [frame, p] : position)
      extend(p);
    for (const auto& [id, p] : centre)
      extend(p);
    const double pad = options.radius;
    world = cv::Rect2d(min_x - pad, min_y - pad, max_x - min_x + 2 * pad, max_y - min_y + 2 * pad);
  }

  // The plot area takes the route's aspect ratio within plot_width x plot_height.
  const double fit =
      std::min(options.plot_width / std::max(world.width, 1e-6), options.plot_height / std::max(world.height, 1e-6));
  const cv::Rect area(kMargin, kTitleHeight, std::max(1, static_cast<int>(std::lround(world.width * fit))),
                      std::max(1, static_cast<int>(std::lround(world.height * fit))));
  constexpr int kLegendFixedRows = 14;  // heading, symbol rows, map size rows and gaps
  const int legend_height = kLineHeight * (kLegendFixedRows + static_cast<int>(options.legend.size()));
  const int width = kMargin + area.width + kMargin + kLegendWidth;
  const int height = kTitleHeight + std::max(area.height + kScaleBarHeight, legend_height);
  cv::Mat image(height, width, CV_8UC3, kWhite);
  const WorldToImage toImage(world, area);
  cv::rectangle(image, area, kGridColour, 1);

  // Route in frame order, broken at jumps longer than 2R (a new lap starting elsewhere).
  const double jump = 2.0 * options.radius;
  std::vector<std::pair<FrameIndex, cv::Point2d>> route;
  for (const GroundTruthFrame& f : truth)
    route.emplace_back(f.frame, cv::Point2d(f.pose.x, f.pose.y));
  if (route.empty())
    for (const auto& [frame, p] : position)
      route.emplace_back(frame, p);
  std::sort(route.begin(), route.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  for (std::size_t i = 1; i < route.size(); ++i)
  {
    const cv::Point2d& a = route[i - 1].second;
    const cv::Point2d& b = route[i].second;
    if (std::hypot(b.x - a.x, b.y - a.y) <= jump)
      smoothLine(image, toImage(a), toImage(b), kRouteGrey, kRouteThickness);
  }

  // Members as faded dots of their place's colour.
  std::set<FrameIndex> assigned;
  for (const PlaceRecord& node : map.nodes)
  {
    const cv::Scalar colour = fade(placeColour(node.id), kMemberFade);
    for (const cv::Point2d& p : member_points[node.id])
      cv::circle(image, toImage(p), kMemberDot, colour, cv::FILLED, cv::LINE_AA);
    assigned.insert(node.members.begin(), node.members.end());
  }

  // Edges made by a loop closure: first crossed by a frame flagged loop_closure (Valgren's
  // step 4), as opposed to edges made by opening a new place and later re-crossed.
  std::set<std::pair<PlaceId, PlaceId>> loop_edges;
  {
    std::vector<const FrameRecord*> sequence;
    for (const FrameRecord& record : map.frames)
      if (record.node != kNoPlace)
        sequence.push_back(&record);
    std::sort(sequence.begin(), sequence.end(),
              [](const FrameRecord* l, const FrameRecord* r) { return l->frame < r->frame; });
    std::set<std::pair<PlaceId, PlaceId>> crossed;
    for (std::size_t i = 1; i < sequence.size(); ++i)
    {
      if (sequence[i]->node == sequence[i - 1]->node)
        continue;
      const std::pair<PlaceId, PlaceId> key(std::min(sequence[i]->node, sequence[i - 1]->node),
                                            std::max(sequence[i]->node, sequence[i - 1]->node));
      if (crossed.insert(key).second && sequence[i]->loop_closure)
        loop_edges.insert(key);
    }
  }
  // A false link: no pair of the two places' members within 2R.
  auto isFalseLink = [&](PlaceId a, PlaceId b) {
    const auto& pa = member_points[a];
    const auto& pb = member_points[b];
    if (pa.empty() || pb.empty())
      return false;
    for (const cv::Point2d& p : pa)
      for (const cv::Point2d& q : pb)
        if (std::hypot(p.x - q.x, p.y - q.y) <= jump)
          return false;
    return true;
  };
  // Edges go on an overlay blended over the route, so dense loop closures do not hide it.
  cv::Mat overlay = image.clone();
  std::size_t num_loop_edges = 0, num_false = 0;
  for (const EdgeRecord& edge : map.edges)
  {
    const auto a = centre.find(edge.a);
    const auto b = centre.find(edge.b);
    if (a == centre.end() || b == centre.end())
      continue;
    const cv::Point2d pa = toImage(a->second);
    const cv::Point2d pb = toImage(b->second);
    if (isFalseLink(edge.a, edge.b))
    {
      dashedLine(overlay, pa, pb, kFalseColour, kLoopEdgeThickness);
      ++num_false;
    }
    else if (loop_edges.count({ std::min(edge.a, edge.b), std::max(edge.a, edge.b) }))
    {
      smoothLine(overlay, pa, pb, kLoopColour, kLoopEdgeThickness);
      ++num_loop_edges;
    }
    else
    {
      smoothLine(overlay, pa, pb, kEdgeColour, kEdgeThickness);
    }
  }
  cv::addWeighted(overlay, kEdgeOpacity, image, 1.0 - kEdgeOpacity, 0.0, image);

  // Places on top: circle area grows with the member count.
  constexpr double kMinPlaceRadius = 4.0;
  constexpr double kMaxPlaceRadius = 15.0;
  constexpr double kPlaceRadiusPerSqrtMember = 1.4;
  const bool label = map.nodes.size() <= static_cast<std::size_t>(kMaxLabelledPlaces);
  for (const PlaceRecord& node : map.nodes)
  {
    const auto c = centre.find(node.id);
    if (c == centre.end())
      continue;
    const double r = std::clamp(kMinPlaceRadius + kPlaceRadiusPerSqrtMember * std::sqrt(node.members.size()),
                                kMinPlaceRadius, kMaxPlaceRadius);
    const cv::Point2d p = toImage(c->second);
    cv::circle(image, p, static_cast<int>(std::lround(r)), placeColour(node.id), cv::FILLED, cv::LINE_AA);
    cv::circle(image, p, static_cast<int>(std::lround(r)), kBlack, 1, cv::LINE_AA);
    if (label)
      putText(image, std::to_string(node.id), cv::Point(static_cast<int>(p.x + r + 2), static_cast<int>(p.y - r)),
              kLabelScale);
  }

  // Ground-truth frames the map does not hold, as crosses on top of everything.
  std::size_t unassigned = 0;
  for (const GroundTruthFrame& f : truth)
    if (!assigned.count(f.frame))
    {
      const cv::Point2d p = toImage({ f.pose.x, f.pose.y });
      smoothLine(image, p + cv::Point2d(-kCrossHalf, -kCrossHalf), p + cv::Point2d(kCrossHalf, kCrossHalf), kBlack, 1);
      smoothLine(image, p + cv::Point2d(-kCrossHalf, kCrossHalf), p + cv::Point2d(kCrossHalf, -kCrossHalf), kBlack, 1);
      ++unassigned;
    }

  // Title and scale bar.
  putText(image, options.title.empty() ? std::string("topological map over the trajectory") : options.title,
          cv::Point(kMargin, kTitleHeight - 18), kTitleScale, kTextColour, 2);
  {
    const double metres = niceLength(kScaleBarFraction * area.width / toImage.scale());
    const int length = static_cast<int>(std::lround(metres * toImage.scale()));
    const int y = kTitleHeight + area.height + kScaleBarHeight / 2;
    const int x0 = kMargin;
    constexpr int kTick = 6;
    cv::line(image, { x0, y }, { x0 + length, y }, kBlack, 3);
    cv::line(image, { x0, y - kTick }, { x0, y + kTick }, kBlack, 2);
    cv::line(image, { x0 + length, y - kTick }, { x0 + length, y + kTick }, kBlack, 2);
    putText(image, formatMetres(metres), cv::Point(x0 + length + 12, y + 6), kTextScale);
  }

  // Legend panel: symbols, then the map's size, then the caller's figures.
  {
    const int x = kMargin + area.width + kMargin / 2;
    int y = kTitleHeight + kLineHeight;
    constexpr int kSymbol = 30;
    auto row = [&](const std::string& text) {
      putText(image, text, cv::Point(x + kSymbol + 10, y + 5), kTextScale);
      y += kLineHeight;
    };
    putText(image, "legend", cv::Point(x, y), kTextScale * 1.2, kTextColour, 2);
    y += kLineHeight + 4;
    cv::line(image, { x, y }, { x + kSymbol, y }, kRouteGrey, kRouteThickness, cv::LINE_AA);
    row("route (ground truth)");
    cv::circle(image, { x + kSymbol / 2, y }, 8, placeColour(1), cv::FILLED, cv::LINE_AA);
    cv::circle(image, { x + kSymbol / 2, y }, 8, kBlack, 1, cv::LINE_AA);
    row("place (area ~ members), id");
    cv::circle(image, { x + kSymbol / 2, y }, kMemberDot + 1, fade(placeColour(1), kMemberFade), cv::FILLED);
    row("member frame, place colour");
    cv::line(image, { x, y }, { x + kSymbol, y }, kEdgeColour, kEdgeThickness, cv::LINE_AA);
    row("edge");
    cv::line(image, { x, y }, { x + kSymbol, y }, kLoopColour, kLoopEdgeThickness, cv::LINE_AA);
    row("edge made by a loop closure");
    dashedLine(image, { double(x), double(y) }, { double(x + kSymbol), double(y) }, kFalseColour, kLoopEdgeThickness);
    row("false link (no members within 2R)");
    cv::line(image, { x + kSymbol / 2 - kCrossHalf, y - kCrossHalf }, { x + kSymbol / 2 + kCrossHalf, y + kCrossHalf },
             kBlack);
    cv::line(image, { x + kSymbol / 2 - kCrossHalf, y + kCrossHalf }, { x + kSymbol / 2 + kCrossHalf, y - kCrossHalf },
             kBlack);
    row("frame not in the map");
    y += kLineHeight / 2;
    char buffer[160];
    std::snprintf(buffer, sizeof(buffer), "%zu places, %zu edges, %zu frames", map.nodes.size(), map.edges.size(),
                  map.frames.size());
    putText(image, buffer, cv::Point(x, y), kTextScale);
    y += kLineHeight;
    std::snprintf(buffer, sizeof(buffer), "%zu loop-closure edge%s, %zu false link%s", num_loop_edges,
                  num_loop_edges == 1 ? "" : "s", num_false, num_false == 1 ? "" : "s");
    putText(image, buffer, cv::Point(x, y), kTextScale);
    y += kLineHeight;
    if (unassigned > 0)
    {
      std::snprintf(buffer, sizeof(buffer), "%zu ground-truth frames not in the map", unassigned);
      putText(image, buffer, cv::Point(x, y), kTextScale);
      y += kLineHeight;
    }
    y += kLineHeight / 2;
    for (const std::string& line : options.legend)
    {
      putText(image, line, cv::Point(x, y), kTextScale);
      y += kLineHeight;
    }
  }
  return image;
}

cv::Mat drawPrecisionRecall(const std::vector<PrCurve>& curves, const PrPlotOptions& options)
{
  if (options.size <= 0)
    throw std::invalid_argument("size must be > 0 px, got " + std::to_string(options.size));
  constexpr int kAxisMargin = 70;
  constexpr int kPrTitleHeight = 80;
  constexpr int kTicks = 10;
  constexpr int kPointDot = 3;
  constexpr std::size_t kMaxDottedPoints = 150;
  static const cv::Scalar kCurveColours[] = { { 200, 90, 20 },  { 20, 120, 230 }, { 40, 160, 40 },
                                              { 160, 40, 160 }, { 30, 30, 200 },  { 60, 60, 60 } };

  const int s = options.size;
  const int legend_height = static_cast<int>(curves.size()) * 2 * kLineHeight + kLineHeight;
  const int width = kAxisMargin + s + kMargin;
  const int height = kPrTitleHeight + s + kAxisMargin + legend_height;
  cv::Mat image(height, width, CV_8UC3, kWhite);
  const cv::Point origin(kAxisMargin, kPrTitleHeight + s);
  auto toImage = [&](double recall, double precision) {
    return cv::Point2d(origin.x + recall * s, origin.y - precision * s);
  };

  // Grid, axes, tick labels.
  for (int i = 0; i <= kTicks; ++i)
  {
    const double v = static_cast<double>(i) / kTicks;
    cv::line(image, toImage(v, 0), toImage(v, 1), kGridColour, 1);
    cv::line(image, toImage(0, v), toImage(1, v), kGridColour, 1);
    char label[16];
    std::snprintf(label, sizeof(label), "%.1f", v);
    putText(image, label, cv::Point(static_cast<int>(toImage(v, 0).x) - 12, origin.y + 22), kTextScale * 0.8);
    putText(image, label, cv::Point(origin.x - 40, static_cast<int>(toImage(0, v).y) + 5), kTextScale * 0.8);
  }
  cv::rectangle(image, toImage(0, 1), toImage(1, 0), kBlack, 1);
  putText(image, "recall", cv::Point(origin.x + s / 2 - 25, origin.y + 50), kTextScale);
  putText(image, "precision", cv::Point(origin.x - 40, kPrTitleHeight - 14), kTextScale);
  putText(image, options.title.empty() ? std::string("revisit precision-recall") : options.title,
          cv::Point(kAxisMargin, kPrTitleHeight - 45), kTitleScale, kTextColour, 2);

  // Curves, thresholds descending = recall ascending; the 100%-precision point circled.
  // The legend sits under the axes, where no curve can hide it.
  int legend_y = origin.y + kAxisMargin + kLineHeight / 2;
  for (std::size_t c = 0; c < curves.size(); ++c)
  {
    const PrCurve& curve = curves[c];
    const cv::Scalar colour = kCurveColours[c % (sizeof(kCurveColours) / sizeof(kCurveColours[0]))];
    std::vector<cv::Point2d> points;
    for (const PrPoint& p : curve.points)
      if (std::isfinite(p.counts.precision()) && std::isfinite(p.counts.recall()))
        points.push_back(toImage(p.counts.recall(), p.counts.precision()));
    for (std::size_t i = 1; i < points.size(); ++i)
      smoothLine(image, points[i - 1], points[i], colour, 2);
    if (points.size() <= kMaxDottedPoints)
      for (const cv::Point2d& p : points)
        cv::circle(image, p, kPointDot, colour, cv::FILLED, cv::LINE_AA);
    if (std::isfinite(curve.threshold_at_full_precision))
      cv::circle(image, toImage(curve.recall_at_full_precision, 1.0), 8, colour, 2, cv::LINE_AA);

    char line[200];
    cv::line(image, { origin.x + 15, legend_y - 5 }, { origin.x + 45, legend_y - 5 }, colour, 3, cv::LINE_AA);
    std::snprintf(line, sizeof(line), "%s (%zu revisits)", curve.name.c_str(), curve.ground_truth);
    putText(image, line, cv::Point(origin.x + 55, legend_y), kTextScale);
    legend_y += kLineHeight;
    if (points.empty())
      std::snprintf(line, sizeof(line), "no prediction to sweep");
    else
      std::snprintf(line, sizeof(line), "recall at 100%% precision %s (threshold %s), max F1 %s (threshold %s)",
                    formatValue(curve.recall_at_full_precision, "%.3f").c_str(),
                    formatValue(curve.threshold_at_full_precision, "%.3g").c_str(),
                    formatValue(curve.max_f1, "%.3f").c_str(), formatValue(curve.threshold_at_max_f1, "%.3g").c_str());
    putText(image, line, cv::Point(origin.x + 55, legend_y), kTextScale);
    legend_y += kLineHeight;
  }
  return image;
}

void writePng(const cv::Mat& image, const std::string& path)
{
  std::vector<unsigned char> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes))
    throw std::runtime_error("cannot encode the picture for '" + path + "' as PNG");
  writeFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace omni_topo_slam
