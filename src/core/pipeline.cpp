#include "omni_topo_slam/core/pipeline.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <set>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/stats.h"

namespace omni_topo_slam
{
namespace
{
const Params& validated(const Params& params)
{
  validate(params);
  return params;
}

/// The segmentation's parameters under the pipeline's one circular-geometry switch (panorama_wrap),
/// its scale relative to the feature width: a 2048 px camera is segmented as its 1024 px copy.
JsegParams segmentationParams(const Params& params)
{
  JsegParams p = params.segmentation;
  p.wrap = params.map.wrap;
  p.reference_width = params.features.width;
  return p;
}

/// Region label of every feature, read from the label map (x wraps, y clamps).
void assignRegions(FeatureSet& features, const cv::Mat1i& labels)
{
  for (std::size_t i = 0; i < features.size(); ++i)
  {
    const cv::Point2f& pt = features.keypoints[i].pt;
    const int x = static_cast<int>(std::lround(pt.x)) % labels.cols;
    const int y = std::clamp(static_cast<int>(std::lround(pt.y)), 0, labels.rows - 1);
    features.regions[i] = labels(y, x < 0 ? x + labels.cols : x);
  }
}
}  // namespace

Pipeline::Pipeline(const Params& params)
  : params_(validated(params))
  , segmenter_(segmentationParams(params))
  , extractor_(params.features, params.map.wrap)
  , similarity_(params.matching, params.gtm, params.verify, params.map.wrap)
  , map_(params.map)
  , place_index_(params.matching)
  , side_(std::make_unique<TaskThread>())
{
}

std::optional<std::string> Pipeline::checkImage(const cv::Mat& image) const
{
  if (image.empty())
    return std::string("empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return concat("unsupported image type (", image.channels(), " channels, depth ", image.depth(),
                  "): expected 8-bit grey or BGR");
  if (image.cols < kMinImageSide || image.rows < kMinImageSide)
    return concat("image ", image.cols, "x", image.rows, " is smaller than ", kMinImageSide, "x", kMinImageSide);
  if (image.cols > kMaxImageSide || image.rows > kMaxImageSide)
    return concat("image ", image.cols, "x", image.rows, " exceeds ", kMaxImageSide, " px per side");
  if (image_size_.area() > 0 && image.size() != image_size_)
    return concat("image size changed to ", image.cols, "x", image.rows, " (the map was built from ", image_size_.width,
                  "x", image_size_.height, " images)");
  return std::nullopt;
}

Pipeline::Extracted Pipeline::extract(const cv::Mat& image, StageTimes& times) const
{
  Extracted out;
  // Segmentation runs on the second core (the side thread) while this one extracts features.
  std::future<Segmentation> segmentation;
  if (params_.segmentation.enabled)
    segmentation = side_->run([this, &image] {
      const auto start = std::chrono::steady_clock::now();
      Segmentation s = segmenter_.segment(image);
      s.times.stages.insert(s.times.stages.begin(), { "segmentation", msSince(start) });
      return s;
    });
  FeatureSet features = extractor_.extract(image, &times);
  if (params_.segmentation.enabled)
  {
    Segmentation s = segmentation.get();
    times.add("segmentation", s.times.get("segmentation"));
    out.labels = s.labels;
    out.num_regions = s.num_regions;
    assignRegions(features, out.labels);
  }
  else
  {
    out.num_regions = 1;
    std::fill(features.regions.begin(), features.regions.end(), 0);
  }
  dropUnassigned(features);
  out.features = std::make_shared<IndexedFeatures>(std::move(features), params_.matching);
  return out;
}

std::vector<Candidate> Pipeline::candidatePlaces(const FeatureSet& features, PlaceId current) const
{
  if (params_.map.max_candidates <= 0)
    return {};  // every place
  std::vector<Candidate> candidates;
  for (const RankedView& r : place_index_.rank(features, static_cast<std::size_t>(params_.map.max_candidates) + 1))
  {
    if (r.place != current && candidates.size() < static_cast<std::size_t>(params_.map.max_candidates))
      candidates.push_back(Candidate{ r.place, r.view });
  }
  // With no vote at all there is nothing worth verifying: an explicit empty list would mean "all".
  if (candidates.empty())
    candidates.push_back(Candidate{ current, -1 });
  return candidates;
}

void Pipeline::startSession()
{
  map_.startSession();
  // A session start ends a loop closure's audit: the features it held go unless a place keeps them.
  const std::vector<FrameIndex> kept = map_.keptFrames();
  for (auto it = features_.begin(); it != features_.end();)
    it = std::binary_search(kept.begin(), kept.end(), it->first) ? std::next(it) : features_.erase(it);
}

void Pipeline::indexViews(PlaceId place)
{
  std::vector<FrameIndex> frames = map_.views(place, static_cast<std::size_t>(params_.matching.rank_views));
  std::vector<FrameIndex>& indexed = indexed_views_[place];
  if (frames == indexed)
    return;
  std::vector<PlaceIndex::View> views;
  for (FrameIndex f : frames)
  {
    if (const auto it = features_.find(f); it != features_.end())
      views.emplace_back(f, it->second);
  }
  place_index_.setViews(place, views);
  indexed = std::move(frames);
}

FrameResult Pipeline::process(const FrameInput& input)
{
  FrameResult result;
  result.record.frame = input.frame;
  result.record.stamp = input.stamp;
  result.record.pose = input.pose;
  if (auto problem = checkImage(input.image))
  {
    result.error = *problem;
    return result;
  }
  if (image_size_.area() == 0)
    image_size_ = input.image.size();

  Extracted ex = extract(input.image, result.times);
  const std::shared_ptr<const IndexedFeatures> current = ex.features;
  result.num_regions = ex.num_regions;
  result.num_features = current->size();
  const bool low_confidence = current->size() < params_.map.min_features;

  // Matching: C against the representatives and members the map asks for, one batch per step,
  // spread over the cores. `compared` keeps every C of this frame: a frame asked for again (a
  // member of the current place compared in step 1 and again for its representative update) is
  // not recomputed, and the result reports the matches with the frame that decided.
  std::map<FrameIndex, Similarity> compared;
  const auto compareWith = [&](const std::vector<FrameIndex>& bases) {
    std::vector<FrameIndex> missing;
    for (FrameIndex b : bases)
    {
      if (compared.find(b) == compared.end() && std::find(missing.begin(), missing.end(), b) == missing.end())
        missing.push_back(b);
    }
    // Indices are built here, one after the other, before the comparisons run in parallel.
    // (OpenCV's FLANN draws from the calling thread's cv::theRNG(), so building them inside the
    // parallel loop would be reproducible too; that change is not measured yet.)
    std::vector<const IndexedFeatures*> base_features;
    for (FrameIndex b : missing)
    {
      const auto it = features_.find(b);
      if (it == features_.end())
        throw std::logic_error(concat("Pipeline: no features stored for frame ", b));
      base_features.push_back(it->second.get());
      base_features.back()->index();
    }
    std::vector<Similarity> results(missing.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(missing.size())), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k)
        results[static_cast<std::size_t>(k)] =
            similarity_.compare(*current, *base_features[static_cast<std::size_t>(k)]);
    });
    for (std::size_t k = 0; k < missing.size(); ++k)
      compared[missing[k]] = std::move(results[k]);
  };
  // The map asks only about the frame it is adding: `query` is input.frame.
  const auto similarity = [&](FrameIndex /*query*/, const std::vector<FrameIndex>& bases) {
    compareWith(bases);
    std::vector<PairSimilarity> out;
    out.reserve(bases.size());
    for (FrameIndex b : bases)
    {
      const Similarity& s = compared.at(b);
      out.emplace_back(s.value, std::isfinite(s.coverage) ? s.coverage : 1.0);
    }
    return out;
  };

  const auto map_start = std::chrono::steady_clock::now();
  // The candidate ranking needs only this frame's features: it runs on the second core while
  // this one compares the frame with the current place's representative (step 1).
  double candidates_ms = 0.0;
  double candidates_wait_ms = 0.0;
  const PlaceId previous_place = map_.currentPlace();
  const PlaceNode* here = map_.place(previous_place);
  std::future<std::vector<Candidate>> ranking;
  // (With revisit_candidates 0 the map asks for the ranking only when step 1 fails: left lazy.)
  if (!low_confidence && map_.numPlaces() > 0 && params_.map.revisit_candidates > 0)
  {
    ranking = side_->run([this, &current, previous_place, &candidates_ms] {
      const auto start = std::chrono::steady_clock::now();
      std::vector<Candidate> ranked = candidatePlaces(current->features(), previous_place);
      candidates_ms = msSince(start);
      return ranked;
    });
    if (here)
      compareWith({ here->record.representative });
  }
  const auto candidates = [&]() {
    const auto start = std::chrono::steady_clock::now();
    std::vector<Candidate> ranked =
        ranking.valid() ? ranking.get() : candidatePlaces(current->features(), previous_place);
    candidates_wait_ms += msSince(start);
    return ranked;
  };

  // A frame's own features must be visible to the map's representative update.
  features_[input.frame] = current;
  result.decision = map_.addFrame(result.record, low_confidence, candidates, similarity);
  if (ranking.valid())
    ranking.wait();  // not asked for (e.g. max_candidates 0: every place)
  const double decision_ms = msSince(map_start);
  const MapDecision& d = result.decision;
  // Keep the features only of frames some place still keeps.
  const PlaceNode* place = map_.place(d.place);
  const bool kept = place && std::find(place->kept.begin(), place->kept.end(), input.frame) != place->kept.end();
  // (A frame of a loop closure under audit may yet represent a place of its own.)
  if (!kept && !map_.holdsFeatures(input.frame))
    features_.erase(input.frame);
  for (FrameIndex f : d.released)
  {
    if (!map_.holdsFeatures(f))
      features_.erase(f);
  }
  // The ranking index follows the views of the place the frame went to (its kept members
  // changed, or its representative, or it is new).
  const auto index_start = std::chrono::steady_clock::now();
  for (const auto& absorbed : d.absorbed)
  {
    place_index_.setViews(absorbed.first, {});
    indexed_views_.erase(absorbed.first);
  }
  indexViews(d.place);
  for (const auto& [known, split] : d.split)
  {
    indexViews(known);
    indexViews(split);
  }
  // Stages: candidate ranking (beside the first comparison), similarity with representatives
  // and members (the decision's wall time but for any wait for the ranking), index upkeep.
  result.times.add("candidates", candidates_ms);
  result.times.add("matching", decision_ms - candidates_wait_ms);
  result.times.add("index", msSince(index_start));

  result.record = map_.frames().back();
  if (const auto it = compared.find(d.base_frame); it != compared.end())
  {
    result.num_tentative = it->second.tentative;
    result.num_inliers = it->second.inliers;
    if (!d.new_place)
      result.heading = it->second.heading;
  }
  if (keep_details_)
  {
    details_.image = input.image.clone();
    details_.labels = ex.labels;
    details_.features = current->features();
    details_.base_frame = d.base_frame;
    const auto it = compared.find(d.base_frame);
    details_.match = it != compared.end() ? it->second : Similarity{};
  }
  result.accepted = true;
  return result;
}

QueryResult Pipeline::query(const cv::Mat& image, std::size_t max_results) const
{
  QueryResult out;
  if (auto problem = checkImage(image))
  {
    out.error = *problem;
    return out;
  }
  if (map_.numPlaces() == 0)
  {
    out.error = "the map is empty";
    return out;
  }
  StageTimes times;
  Extracted ex = extract(image, times);
  return queryFeatures(*ex.features, max_results);
}

QueryResult Pipeline::queryFeatures(const IndexedFeatures& features, std::size_t max_results) const
{
  QueryResult out;
  if (map_.numPlaces() == 0)
  {
    out.error = "the map is empty";
    return out;
  }
  out.num_features = features.size();
  std::vector<Candidate> to_check = candidatePlaces(features.features(), kNoPlace);
  if (params_.map.max_candidates <= 0)
  {
    for (const auto& entry : map_.places())
      to_check.push_back(Candidate{ entry.first, -1 });
  }
  // The frames to compare: the view the index found, as the map would compare it, else the
  // representative. Their indices are built here, the comparisons run in parallel.
  std::vector<std::pair<PlaceId, FrameIndex>> bases;
  std::vector<const IndexedFeatures*> base_features;
  for (const Candidate& candidate : to_check)
  {
    const PlaceNode* place = map_.place(candidate.place);
    if (!place)
      continue;
    const bool view_kept = std::find(place->kept.begin(), place->kept.end(), candidate.view) != place->kept.end();
    const FrameIndex base = view_kept ? candidate.view : place->record.representative;
    const auto it = features_.find(base);
    if (it == features_.end())
      continue;
    bases.emplace_back(candidate.place, base);
    base_features.push_back(it->second.get());
    base_features.back()->index();
  }
  std::vector<Similarity> results(bases.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(bases.size())), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k)
      results[static_cast<std::size_t>(k)] = similarity_.compare(features, *base_features[static_cast<std::size_t>(k)]);
  });
  for (std::size_t k = 0; k < bases.size(); ++k)
  {
    const Similarity& s = results[k];
    // Without a current place every answer is a jump: a look-alike needs the map's coverage too.
    const bool covered = !(s.coverage < params_.map.loop_min_coverage);
    out.ranked.push_back(PlaceScore{ bases[k].first, covered ? s.value : 0.0, covered ? s.inliers : 0,
                                     covered ? s.heading : std::numeric_limits<double>::quiet_NaN(), bases[k].second });
  }
  std::stable_sort(out.ranked.begin(), out.ranked.end(),
                   [](const PlaceScore& a, const PlaceScore& b) { return a.similarity > b.similarity; });
  if (max_results > 0 && out.ranked.size() > max_results)
    out.ranked.resize(max_results);
  out.ok = true;
  return out;
}

void Pipeline::reset()
{
  map_.clear();
  place_index_.clear();
  indexed_views_.clear();
  features_.clear();
  image_size_ = cv::Size();
  details_ = FrameDetails{};
}

void Pipeline::setMapParams(const MapParams& map)
{
  if (map.wrap != params_.map.wrap)
    throw std::invalid_argument(
        "parameter 'panorama_wrap' cannot change on a running pipeline: the features "
        "and similarities of the map were computed with it");
  Params next = params_;
  next.map = map;
  validate(next);
  map_.setParams(map);
  params_ = next;
}

MapState Pipeline::state() const
{
  MapState out;
  out.snapshot = map_.snapshot();
  for (const auto& [id, place] : map_.places())
  {
    out.kept[id] = place.kept;
    out.sims[id] = place.sim;
  }
  out.features = features_;
  out.session = map_.session();
  return out;
}

FrameChange Pipeline::changeOf(const FrameResult& result) const
{
  const std::vector<FrameRecord>& frames = map_.frames();
  if (!result.accepted || frames.empty() || frames.back().frame != result.record.frame)
    throw std::invalid_argument(concat("Pipeline::changeOf: frame ", result.record.frame,
                                       result.accepted ? " is not the pipeline's last frame" : " was rejected"));
  const MapDecision& d = result.decision;
  FrameChange change;
  change.record = frames.back();
  change.position = static_cast<std::int64_t>(frames.size()) - 1;
  change.counts = FrameCounts{ d.base_frame,        d.num_compared,       result.num_regions,
                               result.num_features, result.num_tentative, result.num_inliers };
  std::set<PlaceId> places{ d.place };
  for (const auto& representative : d.representative_changes)
    places.insert(representative.first);
  for (const auto& [known, split] : d.split)
  {
    places.insert(known);
    places.insert(split);
  }
  for (PlaceId id : places)
  {
    const PlaceNode* place = map_.place(id);
    if (!place)
      throw std::invalid_argument(concat("Pipeline::changeOf: the map has no place ", id));
    change.places.push_back(*place);
    for (FrameIndex f : place->kept)
    {
      if (const auto it = features_.find(f); it != features_.end())
        change.features.emplace(f, it->second);
    }
  }
  // A split moves traversals between places anywhere on the run: then every edge is written.
  change.all_edges = !d.split.empty();
  for (const auto& [edge, traversals] : map_.edges())
  {
    if (change.all_edges || edge.first == d.place || edge.second == d.place)
      change.edges.push_back(EdgeRecord{ edge.first, edge.second, traversals });
  }
  for (FrameIndex f : d.moved)
  {
    const auto it = std::lower_bound(frames.begin(), frames.end(), f,
                                     [](const FrameRecord& r, FrameIndex i) { return r.frame < i; });
    if (it != frames.end() && it->frame == f)
      change.moved.push_back(*it);
  }
  change.absorbed = d.absorbed;
  change.similarity = d.similarity;
  for (FrameIndex f : d.released)
  {
    if (features_.count(f) == 0)
      change.released.push_back(f);
  }
  change.next_place_id = map_.nextPlaceId();
  change.session = map_.session();
  return change;
}

void Pipeline::restore(MapState state)
{
  for (const auto& node : state.snapshot.nodes)
  {
    if (state.features.find(node.representative) == state.features.end())
      throw std::invalid_argument(
          concat("restore: no features for the representative ", node.representative, " of place ", node.id));
  }
  map_.restore(state.snapshot, state.kept, state.sims, state.session);
  features_ = std::move(state.features);
  std::map<PlaceId, std::vector<PlaceIndex::View>> views;
  indexed_views_.clear();
  for (const auto& node : state.snapshot.nodes)
  {
    std::vector<FrameIndex>& frames = indexed_views_[node.id];
    frames = map_.views(node.id, static_cast<std::size_t>(params_.matching.rank_views));
    for (FrameIndex f : frames)
    {
      if (const auto it = features_.find(f); it != features_.end())
        views[node.id].emplace_back(f, it->second);
    }
  }
  place_index_.rebuild(views);
  image_size_ = cv::Size();
  for (const auto& entry : features_)
  {
    image_size_ = cv::Size(entry.second->features().image_width, entry.second->features().image_height);
    break;
  }
}

}  // namespace omni_topo_slam
