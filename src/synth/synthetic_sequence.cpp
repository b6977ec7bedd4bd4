#include "omni_topo_slam/synth/synthetic_sequence.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "omni_topo_slam/synth/sensor.h"
#include "omni_topo_slam/synth/texture.h"
#include "omni_topo_slam/synth/world_builder.h"

namespace omni_topo_slam
{
namespace synth
{
namespace
{
constexpr int kMaxLaps = 1000;
constexpr int kMinWidth = 16;
constexpr int kMaxWidth = 16384;
constexpr int kMinHeight = 8;
constexpr int kMaxHeight = 8192;
constexpr double kMaxRateHz = 100.0;
constexpr double kMaxNoiseSigma = 50.0;
/// Panorama width the textures are designed for (detail 1).
constexpr double kReferenceWidth = 2048.0;
constexpr double kMinDetail = 0.25;

// Trajectory shape.
constexpr double kTurnRate = 0.8;            ///< rad/s when turning on the spot
constexpr double kOffsetEase = 8.0;          ///< m over which a lap eases to its lateral offset
constexpr double kWeaveAmplitude = 0.08;     ///< m
constexpr double kWeaveWavelength = 23.0;    ///< m
constexpr double kSpeedWobble = 0.08;        ///< relative
constexpr double kSpeedWobblePeriod = 17.0;  ///< s
constexpr double kHeadingProbe = 0.05;       ///< m, half-baseline of the heading difference
constexpr double kMaxOffset = 0.7;           ///< m, bound of the seeded lap offsets
constexpr double kLap1Offset = 0.55;
constexpr double kLap2Offset = -0.45;
constexpr double kMinStretch = 0.2;  ///< guards the speed correction on tight bends
constexpr int kSubSteps = 32;        ///< integration sub-steps per frame

double smoothstep(double x)
{
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

const SynthOptions& validated(const SynthOptions& o)
{
  o.validate();
  return o;
}

/// Decoding photos at a reduced size is much faster and enough for small panoramas.
int photoReduction(int width)
{
  if (width >= 1536)
    return 2;
  if (width >= 768)
    return 4;
  return 8;
}

double detailFor(int width)
{
  return std::clamp(width / kReferenceWidth, kMinDetail, 1.0);
}

World makeWorld(const SynthOptions& o)
{
  // A folder the user names may hold any photographs; the world's own are a package's files.
  const PhotoLibrary photos = o.texture_dir.empty() ? PhotoLibrary(worldPhotos(o.world), photoReduction(o.width))
                                                    : PhotoLibrary(o.texture_dir, photoReduction(o.width));
  return buildWorld(o.world, o.seed, detailFor(o.width), photos);
}

cv::RNG streamFor(std::uint64_t seed, std::uint64_t purpose)
{
  std::uint64_t s = mixSeed(mixSeed(seed) ^ purpose);
  return cv::RNG(s == 0 ? 1 : s);
}

// Purposes of the sequence's random streams.
constexpr std::uint64_t kTrajectoryStream = 0x7472616a;  // "traj"
constexpr std::uint64_t kLightingStream = 0x6c696768;    // "ligh"
constexpr std::uint64_t kOffsetStream = 0x6f666673;      // "offs"
constexpr std::uint64_t kNoiseStream = 0x6e6f6973;       // "nois"
constexpr std::uint64_t kSensorStream = 0x73656e73;      // "sens"
}  // namespace

void SynthOptions::validate() const
{
  const auto& names = worldNames();
  if (std::find(names.begin(), names.end(), world) == names.end())
  {
    std::string known;
    for (const std::string& n : names)
      known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("world: unknown world '" + world + "' (known: " + known + ")");
  }
  if (laps < 1 || laps > kMaxLaps)
    throw std::invalid_argument("laps: must be in [1, " + std::to_string(kMaxLaps) + "] (got " + std::to_string(laps) +
                                ")");
  if (width < kMinWidth || width > kMaxWidth || width % 2 != 0)
    throw std::invalid_argument("width: must be an even number in [" + std::to_string(kMinWidth) + ", " +
                                std::to_string(kMaxWidth) + "] (got " + std::to_string(width) + ")");
  if (height < kMinHeight || height > kMaxHeight)
    throw std::invalid_argument("height: must be in [" + std::to_string(kMinHeight) + ", " +
                                std::to_string(kMaxHeight) + "] (got " + std::to_string(height) + ")");
  if (max_frames < 0)
    throw std::invalid_argument("max_frames: must be >= 0 (0 = all; got " + std::to_string(max_frames) + ")");
  if (!(rate_hz > 0.0) || rate_hz > kMaxRateHz)
    throw std::invalid_argument("rate_hz: must be in (0, " + std::to_string(kMaxRateHz) + "] (got " +
                                std::to_string(rate_hz) + ")");
  if (!(noise_sigma >= 0.0) || noise_sigma > kMaxNoiseSigma)
    throw std::invalid_argument("noise_sigma: must be in [0, " + std::to_string(kMaxNoiseSigma) + "] (got " +
                                std::to_string(noise_sigma) + ")");
}

SyntheticSequence::SyntheticSequence(const SynthOptions& options)
  : options_(validated(options)), world_(makeWorld(options_)), renderer_(options_.width, options_.height)
{
  buildTrajectory();
}

double SyntheticSequence::lapOffset(int lap) const
{
  if (lap <= 0)
    return 0.0;
  if (lap == 1)
    return kLap1Offset;
  if (lap == 2)
    return kLap2Offset;
  cv::RNG rng = streamFor(options_.seed, kOffsetStream + static_cast<std::uint64_t>(lap));
  const double bound = std::min(kMaxOffset, world_.max_lateral_offset);
  return rng.uniform(-bound, bound);
}

Lighting SyntheticSequence::lapLighting(int lap) const
{
  Lighting l;
  if (lap <= 0)
    return l;
  if (lap == 1)
  {
    // Evening: darker, warm, low sun from the other side.
    l.gain = 0.78;
    l.gamma = 1.12;
    l.cast = cv::Vec3d(0.86, 0.96, 1.10);
    l.sun_azimuth = 2.9;
    l.sun_strength = 0.45;
    return l;
  }
  if (lap == 2)
  {
    // Bright overcast morning: brighter, cold, flat.
    l.gain = 1.12;
    l.gamma = 0.9;
    l.cast = cv::Vec3d(1.10, 1.02, 0.92);
    l.sun_azimuth = -0.7;
    l.sun_strength = 0.15;
    return l;
  }
  cv::RNG rng = streamFor(options_.seed, kLightingStream + static_cast<std::uint64_t>(lap));
  l.gain = rng.uniform(0.72, 1.25);
  l.gamma = rng.uniform(0.85, 1.2);
  l.cast = cv::Vec3d(rng.uniform(0.88, 1.12), rng.uniform(0.88, 1.12), rng.uniform(0.88, 1.12));
  l.sun_azimuth = rng.uniform(-M_PI, M_PI);
  l.sun_strength = rng.uniform(0.1, 0.5);
  return l;
}

void SyntheticSequence::buildTrajectory()
{
  const Route& route = world_.route;
  const double loop = route.length();
  const double dt = 1.0 / options_.rate_hz;
  const double nominal_step = world_.nominal_speed * dt;
  cv::RNG rng = streamFor(options_.seed, kTrajectoryStream);
  const double speed_phase = rng.uniform(0.0, 2.0 * M_PI);
  const double weave_phase = rng.uniform(0.0, 2.0 * M_PI);
  const std::size_t cap =
      options_.max_frames > 0 ? static_cast<std::size_t>(options_.max_frames) : static_cast<std::size_t>(-1);

  double odometer = 0.0;  // distance driven so far (continuous over laps)
  double carry = 0.0;     // distance into the next lap
  double prev_offset = 0.0;
  Pose2D last{};

  auto emit = [&](const Pose2D& pose, int lap, bool reversed) {
    SequenceFrame f;
    f.truth.frame = static_cast<FrameIndex>(frames_.size());
    f.time = static_cast<double>(frames_.size()) * dt;
    f.truth.stamp = kFirstStamp + f.time;
    f.truth.pose = pose;
    f.truth.lap = lap;
    f.reversed = reversed;
    frames_.push_back(f);
    last = pose;
  };

  for (int lap = 0; lap < options_.laps && frames_.size() < cap; ++lap)
  {
    const bool reversed = lapReversed(lap);
    const double target = lapOffset(lap);
    if (lap > 0 && reversed != lapReversed(lap - 1))
    {
      // Turn on the spot to face the other way, easing in and out.
      const int n_turn = std::max(2, static_cast<int>(std::ceil(M_PI / (kTurnRate * dt))));
      const Pose2D start = last;
      for (int k = 1; k <= n_turn && frames_.size() < cap; ++k)
      {
        Pose2D p = start;
        p.yaw = std::remainder(start.yaw + M_PI * smoothstep(static_cast<double>(k) / n_turn), 2.0 * M_PI);
        emit(p, lap, reversed);
      }
    }
    const double from = prev_offset;
    auto offsetAt = [&](double travelled, double odo) {
      return from + (target - from) * smoothstep(travelled / kOffsetEase) +
             kWeaveAmplitude * std::sin(2.0 * M_PI * odo / kWeaveWavelength + weave_phase);
    };
    auto pointAt = [&](double travelled, double odo) {
      const double s = reversed ? -travelled : travelled;
      return route.offsetPoint(s, offsetAt(travelled, odo));
    };
    double travelled = carry;
    while (travelled < loop && frames_.size() < cap)
    {
      const double odo = odometer + (travelled - carry);
      const cv::Point2d p = pointAt(travelled, odo);
      const cv::Point2d ahead = pointAt(travelled + kHeadingProbe, odo + kHeadingProbe);
      const cv::Point2d behind = pointAt(travelled - kHeadingProbe, odo - kHeadingProbe);
      emit({ p.x, p.y, std::atan2(ahead.y - behind.y, ahead.x - behind.x) }, lap, reversed);
      const double t = static_cast<double>(frames_.size()) * dt;
      const double step =
          nominal_step * (1.0 + kSpeedWobble * std::sin(2.0 * M_PI * t / kSpeedWobblePeriod + speed_phase));
      // The offset path is shorter (inside of a bend) or longer than the centre line by the
      // factor 1 - curvature * offset: advance the centre line in sub-steps so that the robot
      // covers `step` metres of its own path whatever the bends.
      for (int k = 0; k < kSubSteps; ++k)
      {
        const double stretch = 1.0 - route.curvature(reversed ? -travelled : travelled) * offsetAt(travelled, odo);
        travelled += step / kSubSteps / std::max(kMinStretch, stretch);
      }
    }
    odometer += travelled - carry;
    carry = travelled - loop;
    prev_offset = target;
  }
}

std::vector<GroundTruthFrame> SyntheticSequence::groundTruth() const
{
  std::vector<GroundTruthFrame> out;
  out.reserve(frames_.size());
  for (const SequenceFrame& f : frames_)
    out.push_back(f.truth);
  return out;
}

cv::Mat SyntheticSequence::renderFrame(std::size_t i) const
{
  const SequenceFrame& f = frames_.at(i);
  RenderFlags flags;
  flags.occluders = options_.occluders;
  flags.noise_sigma = options_.noise_sigma;
  flags.noise_seed = mixSeed(mixSeed(options_.seed ^ kNoiseStream) + static_cast<std::uint64_t>(i));
  cv::Mat image = renderer_.render(world_, f.truth.pose, f.time, lapLighting(f.truth.lap), flags);
  applySensorModel(world_.sensor, image,
                   mixSeed(mixSeed(options_.seed ^ kSensorStream) + static_cast<std::uint64_t>(i)));
  return image;
}

cv::Mat SyntheticSequence::renderPanorama(const Pose2D& pose, double time, const Lighting& lighting,
                                          const RenderFlags& flags) const
{
  return renderer_.render(world_, pose, time, lighting, flags);
}

}  // namespace synth
}  // namespace omni_topo_slam
