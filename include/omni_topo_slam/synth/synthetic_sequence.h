/**
 * @file synthetic_sequence.h
 * @brief A deterministic synthetic omnidirectional sequence: a world, a multi-lap trajectory
 * with ground truth, per-lap lighting, and the panoramas along it (what make_synthetic_bag
 * writes to a bag).
 *
 * Trajectory: the robot drives the world's closed route at its nominal speed (+-8 %, a slow
 * seeded oscillation), one frame every 1/rate_hz seconds. Lap pattern: lap k is driven in
 * reverse when k % 3 == 2 (lap 2 of 3 is the reverse lap); before a change of direction the
 * robot turns on the spot by 180 degrees (about 4 s, counted in the new lap). Lateral offsets
 * from the route (left positive, in the forward direction): lap 0: 0 m, lap 1: +0.55 m,
 * lap 2: -0.45 m, later laps seeded in [-0.7, 0.7] m; each lap eases from the previous offset
 * over its first 8 m, and a +-0.08 m weave is added throughout. Lighting: lap 0 nominal,
 * lap 1 darker and warm with a low sun from the other side (evening), lap 2 brighter, cold and
 * flat (overcast), later laps seeded (gain 0.72..1.25, gamma 0.85..1.2, casts +-12 %).
 * Ground-truth yaw is the direction of travel (the tangent of the offset path).
 *
 * Stamps: frame i is stamped kFirstStamp + i / rate_hz seconds.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/synth/renderer.h"
#include "omni_topo_slam/synth/world.h"

namespace omni_topo_slam
{
namespace synth
{
/** @brief What to generate. */
struct SynthOptions
{
  std::string world = "campus";  ///< one of worldNames()
  std::uint64_t seed = 1;        ///< varies details, walkers, noise, later laps' lighting
  int laps = 3;                  ///< >= 1
  int width = 2048;              ///< panorama width (px), even, 16..16384
  int height = 618;              ///< panorama height (px), 8..8192
  std::int64_t max_frames = 0;   ///< cap on the number of frames, 0 = all
  double rate_hz = 5.0;          ///< frame rate (Hz), (0, 100]
  /// Folder of photographs; empty = the world's own (worldPhotos(): mate-backgrounds for campus
  /// and corridors, lomiri-wallpapers-16.04 for the museum).
  std::string texture_dir;
  double noise_sigma = 2.0;  ///< sensor noise (grey levels), [0, 50]
  bool occluders = true;     ///< walking people

  /** @throws std::invalid_argument naming the first bad field and its allowed range. */
  void validate() const;
};

/** @brief One frame's pose plus what the renderer needs besides it. */
struct SequenceFrame
{
  GroundTruthFrame truth;
  bool reversed = false;  ///< driving the route backwards (or turning towards it)
  double time = 0.0;      ///< seconds since the first frame
};

/** @brief The sequence: built once (world, trajectory), frames rendered on demand. */
class SyntheticSequence
{
public:
  static constexpr double kFirstStamp = 1290000000.0;  ///< s, stamp of frame 0

  /** @throws std::invalid_argument for bad options (see SynthOptions::validate) or textures. */
  explicit SyntheticSequence(const SynthOptions& options);

  std::size_t size() const { return frames_.size(); }
  const SynthOptions& options() const { return options_; }
  const World& world() const { return world_; }
  const PanoramaRenderer& renderer() const { return renderer_; }
  /** @brief Per-frame ground truth (frame index, stamp, pose, lap). */
  std::vector<GroundTruthFrame> groundTruth() const;
  const SequenceFrame& frame(std::size_t i) const { return frames_.at(i); }

  /**
   * @brief Frame i as the camera sees it (bgr8): lap lighting, walkers, seeded noise, then the
   * world's sensor model (applySensorModel(); nothing for campus and corridors).
   */
  cv::Mat renderFrame(std::size_t i) const;
  /** @brief Any pose/time/lighting, with the given flags (no noise unless asked, no sensor model). */
  cv::Mat renderPanorama(const Pose2D& pose, double time, const Lighting& lighting, const RenderFlags& flags) const;

  /** @brief The lighting of a lap (lap 0: Lighting{}). */
  Lighting lapLighting(int lap) const;
  /** @brief Whether lap `lap` is driven in reverse (lap % 3 == 2). */
  static bool lapReversed(int lap) { return lap % 3 == 2; }
  /** @brief Lateral offset target of a lap (m, left of the forward direction). */
  double lapOffset(int lap) const;

private:
  void buildTrajectory();

  SynthOptions options_;
  World world_;
  PanoramaRenderer renderer_;
  std::vector<SequenceFrame> frames_;
};

}  // namespace synth
}  // namespace omni_topo_slam
