/**
 * @file pipeline.h
 * @brief The whole per-frame method, ROS-free: segmentation -> features -> region groups ->
 * candidate places -> similarity (matching + GTM) -> topological map.
 *
 * The node, the nodelet, the offline tool and the tests all drive this one class.
 */
#pragma once

#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/features/mser_sift.h"
#include "omni_topo_slam/core/map_state.h"
#include "omni_topo_slam/core/mapping/place_graph.h"
#include "omni_topo_slam/core/matching/place_index.h"
#include "omni_topo_slam/core/matching/similarity.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/segmentation/jseg.h"
#include "omni_topo_slam/core/task_thread.h"

namespace omni_topo_slam
{
/** @brief One image handed to the pipeline. */
struct FrameInput
{
  cv::Mat image;               ///< CV_8UC3 (BGR) or CV_8UC1
  double stamp = 0.0;          ///< s
  FrameIndex frame = -1;       ///< index in the input stream
  std::optional<Pose2D> pose;  ///< pose at the stamp, if known
};

/** @brief Everything decided and measured for one frame. */
struct FrameResult
{
  bool accepted = false;  ///< false: the frame was rejected (see `error`), map unchanged
  std::string error;      ///< why the frame was rejected
  FrameRecord record;     ///< the frame as stored in the map
  MapDecision decision;
  int num_regions = 0;
  int num_features = 0;
  int num_tentative = 0;  ///< tentative matches with the chosen representative
  int num_inliers = 0;    ///< GTM and verification survivors with the chosen representative
  /// Heading of the frame relative to decision.base_frame, the representative or member it was
  /// compared with (rad, see PanoramicFit::heading); NaN for a new place or when unknown.
  double heading = std::numeric_limits<double>::quiet_NaN();
  StageTimes times;  ///< ms per stage: segmentation, mser, descriptors, matching, map
};

/** @brief A place ranked for a query image. */
struct PlaceScore
{
  PlaceId place = kNoPlace;
  double similarity = 0.0;
  int inliers = 0;
  double heading = std::numeric_limits<double>::quiet_NaN();  ///< rad, relative to `frame`
  FrameIndex frame = -1;  ///< the frame of the place compared: its representative or the member the index found
};

/** @brief The answer to "where am I" for an image. */
struct QueryResult
{
  bool ok = false;
  std::string error;
  std::vector<PlaceScore> ranked;  ///< by decreasing similarity
  int num_features = 0;
};

/** @brief Intermediate products of the last frame, kept only on request (debug images). */
struct FrameDetails
{
  cv::Mat image;
  cv::Mat1i labels;
  FeatureSet features;
  FrameIndex base_frame = -1;
  Similarity match;  ///< matches with base_frame
};

/** @brief The per-frame method over a growing map. One writer thread. */
class Pipeline
{
public:
  /// Smallest image side accepted (JSEG's lower limit).
  static constexpr int kMinImageSide = 64;
  /// Largest image side accepted (a huge image would stall the worker for seconds).
  static constexpr int kMaxImageSide = 16384;

  /// @throws std::invalid_argument for parameters out of range (naming the parameter)
  explicit Pipeline(const Params& params);

  /// Processes one frame; a malformed image is rejected with a reason, the map untouched.
  FrameResult process(const FrameInput& input);

  /// Ranks places for an image without changing the map.
  QueryResult query(const cv::Mat& image, std::size_t max_results) const;
  /**
   * @brief query() for features already extracted (a frame of another map, mergeMaps): the
   * place index ranks the places, the best max_candidates are verified (C with the view the
   * index found), and a place whose matches miss map_loop_min_coverage scores 0.
   */
  QueryResult queryFeatures(const IndexedFeatures& features, std::size_t max_results) const;

  /// Why an image cannot be processed, or nullopt if it can.
  std::optional<std::string> checkImage(const cv::Mat& image) const;

  const PlaceGraph& map() const { return map_; }
  MapSnapshot snapshot() const { return map_.snapshot(); }
  bool setLabel(PlaceId place, const std::string& label) { return map_.setLabel(place, label); }
  /// Clears the map and every stored feature.
  void reset();
  /// A new mapping session on the same map (no edge from the last place).
  void startSession();

  /// Features of every kept member (what persistence stores).
  const FeatureMap& features() const { return features_; }
  /// The map's whole persistent state (what a database holds); a copy, O(frames).
  MapState state() const;
  /**
   * @brief What the last processed frame changed in the persistent state (what a database
   * commits per frame); O(the places it changed), not O(frames).
   * @param result what process() returned for the pipeline's last frame
   * @throws std::invalid_argument if `result` is rejected or not the pipeline's last frame
   */
  FrameChange changeOf(const FrameResult& result) const;
  /**
   * @brief Replaces the map and features by `state` (loading). The features must cover every
   * place's kept members.
   * @throws std::invalid_argument if a representative has no features; the pipeline is
   * unchanged then
   */
  void restore(MapState state);

  /// Keep the intermediate products of each frame for lastDetails() (costs a copy per frame).
  void setKeepDetails(bool keep) { keep_details_ = keep; }
  const FrameDetails& lastDetails() const { return details_; }

  const Params& params() const { return params_; }
  /**
   * @brief Changes the map's decision parameters between two frames (e.g. join_threshold tuned
   * live): the next process() and query() use them. Not while a frame is processed: the
   * pipeline has one writer, so the caller serialises this with process() as with reset().
   * @throws std::invalid_argument naming the parameter for a value out of its range (validate()
   * of params.h) or for panorama_wrap, which shapes the stored features and cannot change on a
   * running pipeline; nothing changes then
   */
  void setMapParams(const MapParams& map);
  /// Size of the images the map was built from (0x0 before the first frame).
  cv::Size imageSize() const { return image_size_; }

  /** @brief Features of an image grouped by region. */
  struct Extracted
  {
    std::shared_ptr<IndexedFeatures> features;
    cv::Mat1i labels;
    int num_regions = 0;
  };
  /// Segmentation and features of one image, without touching the map (studies, queries).
  Extracted extract(const cv::Mat& image, StageTimes& times) const;
  /// C between two described images, as the map computes it.
  Similarity compare(const IndexedFeatures& current, const IndexedFeatures& base) const
  {
    return similarity_.compare(current, base);
  }

private:
  std::vector<Candidate> candidatePlaces(const FeatureSet& features, PlaceId current) const;
  /// Gives the ranking index the place's current views (when they changed).
  void indexViews(PlaceId place);

  Params params_;
  JsegSegmenter segmenter_;
  FeatureExtractor extractor_;
  SimilarityMeasure similarity_;
  PlaceGraph map_;
  PlaceIndex place_index_;
  /// The views of each place the index holds (what indexViews last gave it).
  std::map<PlaceId, std::vector<FrameIndex>> indexed_views_;
  FeatureMap features_;
  cv::Size image_size_;
  bool keep_details_ = false;
  FrameDetails details_;
  /// Runs the segmentation and the candidate ranking beside the calling thread: one thread for
  /// the pipeline's life, not one per frame (task_thread.h says why).
  std::unique_ptr<TaskThread> side_;
};

}  // namespace omni_topo_slam
