/**
 * @file ground_truth.h
 * @brief Ground-truth trajectories: one pose per frame, as written by make_synthetic_bag and read
 * by evaluate_map. CSV header: `frame,stamp_sec,x,y,yaw,lap` (lap optional when reading).
 */
#pragma once

#include <string>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/** @brief The true pose of one frame. */
struct GroundTruthFrame
{
  FrameIndex frame = -1;
  double stamp = 0.0;  ///< s
  Pose2D pose;         ///< map frame, m and rad
  int lap = -1;        ///< lap number (0-based), -1 if unknown
};

/// Writes the CSV (atomically). @throws std::runtime_error.
void writeGroundTruthCsv(const std::vector<GroundTruthFrame>& frames, const std::string& path);

/// Reads the CSV; the `lap` column may be absent. @throws std::runtime_error naming the line.
std::vector<GroundTruthFrame> readGroundTruthCsv(const std::string& path);

/** @brief A pose with its time, e.g. one odometry message. */
struct StampedPose
{
  double stamp = 0.0;  ///< s
  Pose2D pose;
};

/**
 * @brief The ground truth of a map's frames sampled from a trajectory (e.g. a bag's odometry):
 * each frame takes the pose whose stamp is nearest the frame's own stamp.
 *
 * Frames farther than `max_gap` seconds from every pose get no ground truth and are left out
 * (counted in `*skipped` when given); laps are unknown (-1). The result is ordered by frame.
 * @throws std::invalid_argument if max_gap is negative or not a number.
 */
std::vector<GroundTruthFrame> groundTruthAtStamps(const std::vector<FrameRecord>& frames,
                                                  std::vector<StampedPose> trajectory, double max_gap,
                                                  std::size_t* skipped = nullptr);

}  // namespace omni_topo_slam
