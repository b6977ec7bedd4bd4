/**
 * The indoor `museum` world (see world.h), built unlike campus and corridors: a figure of eight
 * instead of a rounded rectangle, rooms of very different sizes, photographs of another Debian
 * package (lomiri-wallpapers-16.04) and its own sensor model.
 *
 * Plan (map metres; the route's corners C0..C6 in driving order, radius 1 m):
 *
 *            y=19 +----------- north gallery -------------+ diag
 *                 | end  [  twin section A, x 2..13  ]     \     east gallery x 18..22
 *            y=15 +--+  +------------------------------+    \    |
 *                    |NA|   north arm (windows)          C3  C2  |
 *            y=7  +--+  +--+                                     |
 *     west        | atrium  |---- service corridor (plain) --- C1|
 *  C0 corridor -->|  -7..7  |        y -1.5..1.5, x 7..18        |
 *  dark  (windows)|  cross  |                                    +  y=-1.5
 *  gallery        +--+  +--+
 *  x -24..-20        |SC|  south corridor (plain, 2.2 m wide)
 *  (lights off)      |  |
 *            y=-17 +-+  +---------------------------+
 *  C6    south gallery [ twin section B, x -16..-5 ] C5
 *            y=-21 +---------------------------------+ x=2
 *
 * The route runs C0 (-22, 0) -> C1 (20, 0) -> C2 (20, 12) -> C3 (15, 17) -> C4 (0, 17) ->
 * C5 (0, -19) -> C6 (-22, -19) -> C0: east through the atrium, round the east loop
 * counter-clockwise, south through the atrium (crossing the first pass at the origin), round the
 * west loop clockwise. Twin section B is section A moved by kTwinShift, passed heading west both
 * times.
 */
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/synth/paint.h"
#include "omni_topo_slam/synth/world_builder.h"

namespace omni_topo_slam
{
namespace synth
{
namespace
{
// ---- layout ----------------------------------------------------------------------------------
const std::vector<cv::Point2d> kCorners = { { -22.0, 0.0 }, { 20.0, 0.0 },  { 20.0, 12.0 },  { 15.0, 17.0 },
                                            { 0.0, 17.0 },  { 0.0, -19.0 }, { -22.0, -19.0 } };
constexpr double kCornerRadius = 1.0;
constexpr double kCameraHeight = 1.5;  // m: a mast-mounted panoramic camera on a guide robot
constexpr double kSpeed = 1.2;         // m/s
constexpr double kMaxLateralOffset = 0.6;

constexpr double kAtriumHalf = 7.0;  // the atrium is [-7, 7] x [-7, 7]
constexpr double kAtriumHeight = 7.0;
constexpr double kDoorHeight = 2.6;  // openings of the atrium
constexpr double kCorridorHeight = 2.8;
constexpr double kGalleryHeight = 4.0;
constexpr double kGalleryHalf = 2.0;
constexpr double kServiceHalf = 1.5;  // east service corridor, plain
constexpr double kWestHalf = 1.5;     // west corridor, windows
constexpr double kNorthArmHalf = 1.2;
constexpr double kSouthHalf = 1.1;   // south corridor, plain and narrow
constexpr double kServiceX1 = 18.0;  // where the service corridor meets the east gallery
constexpr double kDarkX = -20.0;     // the dark gallery is x < kDarkX
constexpr double kDarkX0 = -24.0;
constexpr double kNorthY = 17.0;   // north gallery centre line
constexpr double kSouthY = -19.0;  // south gallery centre line
constexpr double kNorthEndX = -2.0;
constexpr double kSouthEndX = 2.0;
constexpr double kTwinX0 = 2.0;  // twin section A: x in [kTwinX0, kTwinX1] of the north gallery
constexpr double kTwinX1 = 13.0;
const cv::Point2d kTwinShift(-18.0, -36.0);  // section B = A + shift (multiples of the floor tile)

// ---- resolutions (texels per metre at detail 1) ------------------------------------------------
constexpr double kWallPpm = 100.0;
constexpr double kAtriumPpm = 60.0;
constexpr double kFloorPpm = 100.0;
constexpr double kCeilingPpm = 50.0;
constexpr double kSkylightPpm = 40.0;
constexpr double kPersonPpm = 120.0;
constexpr double kSpritePpm = 80.0;
constexpr double kFloorTile = 2.0;        // m: the period of every floor texture
constexpr double kGalleryCeilingU = 3.0;  // m: the period of the gallery ceiling along x
constexpr double kGalleryCeilingV = 2.0;  // and along y

// ---- photographs (lomiri-wallpapers-16.04) ------------------------------------------------------
constexpr const char* kPackage = "lomiri-wallpapers-16.04";
constexpr const char* kPhotoDir = "/usr/share/backgrounds";
constexpr const char* kBridge = "Bridge_by_Sander_Klootwijk";  // sky through cables: the roof
constexpr const char* kDragonfly = "Dragonfly_by_Bolly";       // leaves against the sky
constexpr const char* kFig = "Picture_0B_by_freespace";        // a red bowl on concrete
constexpr const char* kBrushes = "Picture_1A_by_freespace";    // paint brushes
constexpr const char* kWine = "Wine_by_Jakkub_Mede";           // a room with a cork floor
constexpr const char* kAitzgorri = "aitzgorri_by_Aitzol_Berasategi";
constexpr const char* kPattern = "analogpattern_by_Peter_Nerlich";  // a speckled surface
constexpr const char* kFree = "free_by_Peter_Nerlich";              // a bird under lamps
constexpr const char* kFriends = "friends_by_Aitzol_Berasategi";    // dogs at a timber wall
constexpr const char* kClock = "greentock_by_Peter_Nerlich";
constexpr const char* kLife = "life_by_Aitzol_Berasategi";  // a creek in a wood
constexpr const char* kPicos = "picosdeeuropa_by_Aitzol_Berasategi";
constexpr const char* kSeeding = "seeding_by_Clements_Engelhardt";  // dandelions
constexpr const char* kSunset = "sunset_by_Aitzol_Berasategi";
const char* const kAllPhotos[] = { kBridge, kDragonfly, kFig,   kBrushes, kWine,  kAitzgorri, kPattern,
                                   kFree,   kFriends,   kClock, kLife,    kPicos, kSeeding,   kSunset };
/// What hangs in the galleries.
const char* const kPaintings[] = { kAitzgorri, kPicos, kSunset, kLife,    kSeeding, kDragonfly,
                                   kBrushes,   kFig,   kFree,   kFriends, kClock,   kWine };
constexpr int kPaintingCount = sizeof(kPaintings) / sizeof(kPaintings[0]);

// ---- colours (BGR) ---------------------------------------------------------------------------
const cv::Scalar kPlainPaint(206, 212, 215);  // service corridors: pale grey
const cv::Scalar kSkirting(60, 62, 64);
const cv::Scalar kDarkPaint(24, 25, 27);
const cv::Scalar kGalleryRed(52, 48, 118);
const cv::Scalar kGalleryGreen(78, 104, 64);
const cv::Scalar kGalleryBlue(112, 82, 52);
const cv::Scalar kStone(178, 188, 194);

/// Where a wall must stay bare (an opening below a lintel): [u0, u1] metres along it.
using KeepOut = std::vector<std::pair<double, double>>;
/// Paints a wall texture `length` metres long, given where it must stay bare.
using Painter = std::function<cv::Mat(double length, const KeepOut& keep_out)>;

/// A region of a photograph (x, y, w, h as fractions of its size).
cv::Mat region(const cv::Mat& photo, const cv::Rect2d& r)
{
  const cv::Rect px(static_cast<int>(r.x * photo.cols), static_cast<int>(r.y * photo.rows),
                    std::max(1, static_cast<int>(r.width * photo.cols)),
                    std::max(1, static_cast<int>(r.height * photo.rows)));
  return photo(px & cv::Rect(0, 0, photo.cols, photo.rows)).clone();
}
/// Where the photograph of the dogs shows bare timber: brown planks, and grey boards below them.
const cv::Rect2d kPlanks(0.56, 0.48, 0.3, 0.15);
const cv::Rect2d kBoards(0.09, 0.63, 0.42, 0.1);

bool clear(double u0, double u1, const KeepOut& keep_out)
{
  for (const auto& [k0, k1] : keep_out)
    if (u0 < k1 && k0 < u1)
      return false;
  return true;
}

/**
 * A framed picture centred at height z_centre: moulding, mount, the photograph, a small picture
 * light above and a label to its right. Returns the width used (frame and label).
 */
double framedPicture(paint::Canvas& c, double u0, double z_centre, double w, const cv::Mat& photo,
                     const cv::Scalar& frame, bool mount, cv::RNG& rng)
{
  constexpr double kMoulding = 0.07;
  constexpr double kMount = 0.08;
  constexpr double kMaxHeight = 1.7;
  constexpr double kLabelGap = 0.2;
  constexpr double kLabelW = 0.14;
  const double inner = mount ? kMoulding + kMount : kMoulding;
  // Keep the photograph's aspect ratio (cropped a little at random), within kMaxHeight.
  const double crop_w = rng.uniform(0.75, 1.0);
  const double crop_h = rng.uniform(0.75, 1.0);
  const double aspect = (crop_h * photo.rows) / (crop_w * photo.cols);
  double h = std::min(kMaxHeight, (w - 2 * inner) * aspect + 2 * inner);
  w = std::min(w, (h - 2 * inner) / aspect + 2 * inner);
  const double z0 = z_centre - 0.5 * h;
  c.shade(u0 + 0.03, z0 - 0.05, u0 + w + 0.03, z0 + h - 0.05, 0.75);  // the frame's shadow
  c.fill(u0, z0, u0 + w, z0 + h, frame);
  c.frame(u0, z0, u0 + w, z0 + h, 0.015, frame * 0.6);
  c.frame(u0 + kMoulding - 0.015, z0 + kMoulding - 0.015, u0 + w - kMoulding + 0.015, z0 + h - kMoulding + 0.015, 0.015,
          frame * 1.3);
  if (mount)
    c.fill(u0 + kMoulding, z0 + kMoulding, u0 + w - kMoulding, z0 + h - kMoulding, cv::Scalar(228, 235, 238));
  c.photo(u0 + inner, z0 + inner, u0 + w - inner, z0 + h - inner, photo,
          cv::Rect2d(rng.uniform(0.0, 1.0 - crop_w), rng.uniform(0.0, 1.0 - crop_h), crop_w, crop_h));
  // Picture light: a brass bar on a short arm.
  const double uc = u0 + 0.5 * w;
  c.fill(uc - 0.015, z0 + h, uc + 0.015, z0 + h + 0.14, cv::Scalar(60, 110, 140));
  c.fill(uc - 0.25 * w, z0 + h + 0.12, uc + 0.25 * w, z0 + h + 0.17, cv::Scalar(70, 140, 180));
  // Label: a white card with a few grey lines of "text".
  const double lu = u0 + w + kLabelGap;
  const double lz = z_centre - 0.35;
  c.fill(lu, lz, lu + kLabelW, lz + 0.1, cv::Scalar(238, 240, 240));
  for (int k = 0; k < 4; ++k)
    c.fill(lu + 0.015, lz + 0.075 - 0.018 * k, lu + kLabelW - 0.015 - 0.03 * (k % 2), lz + 0.082 - 0.018 * k,
           cv::Scalar(95, 95, 95));
  return w + kLabelGap + kLabelW;
}

/// Skirting, and a photograph's fine grain so that paint does not look computer-flat.
void finishWall(paint::Canvas& c, double length, const PhotoLibrary& photos, double grit)
{
  c.fill(0.0, 0.0, length, 0.12, kSkirting);
  paint::photoGrit(c, photos.get(kPattern), grit);
}

/// A gallery wall: coloured paint, a picture rail, framed pictures at eye height.
cv::Mat galleryWall(double length, double height, const cv::Scalar& colour, const KeepOut& keep_out, double ppm,
                    const PhotoLibrary& photos, cv::RNG& rng)
{
  constexpr double kEyeHeight = 1.65;
  paint::Canvas c(length, height, ppm, colour);
  paint::plaster(c, cv::Rect2d(0.0, 0.0, length, height), colour, rng);
  c.fill(0.0, height - 0.6, length, height - 0.56, colour * 1.25);  // picture rail
  const cv::Scalar frames[] = { { 40, 140, 185 }, { 30, 30, 32 }, { 70, 100, 130 }, { 200, 200, 200 } };
  double u = rng.uniform(0.4, 1.2);
  while (u < length - 1.0)
  {
    const double w = std::min(rng.uniform(0.8, 2.2), length - u - 0.6);
    if (w < 0.6 || !clear(u - 0.3, u + w + 0.5, keep_out))
    {
      u += 0.5;
      continue;
    }
    const cv::Mat& photo = photos.get(kPaintings[rng.uniform(0, kPaintingCount)]);
    const double used = framedPicture(c, u, kEyeHeight + rng.uniform(-0.1, 0.15), w, photo, frames[rng.uniform(0, 4)],
                                      rng.uniform(0.0, 1.0) < 0.4, rng);
    u += used + rng.uniform(0.7, 1.8);
  }
  finishWall(c, length, photos, 1.5);
  return c.image();
}

/// Plaster without its rain streaks: fresh indoor paint, only broad unevenness left.
void freshPaint(paint::Canvas& c, const cv::Scalar& colour, cv::RNG& rng)
{
  constexpr double kSmoothing = 0.25;  // m: blurs away the streaks, keeps the blotches
  paint::plaster(c, cv::Rect2d(0.0, 0.0, c.widthMetres(), c.heightMetres()), colour, rng);
  const double sigma = kSmoothing * c.pxPerMetre();
  // Blurred with wrapped borders, so that walls and ceilings that repeat show no seam.
  cv::Mat& img = c.image();
  const int pad = std::min({ static_cast<int>(std::ceil(3.0 * sigma)), img.cols, img.rows });
  cv::Mat padded;
  cv::copyMakeBorder(img, padded, pad, pad, pad, pad, cv::BORDER_WRAP);
  cv::GaussianBlur(padded, padded, cv::Size(), sigma, sigma, cv::BORDER_REFLECT);
  padded(cv::Rect(pad, pad, img.cols, img.rows)).copyTo(img);
}

/// A plain service wall: pale paint and skirting, only near its ends a door or an extinguisher.
cv::Mat plainWall(double length, double height, double ppm, const PhotoLibrary& photos, cv::RNG& rng,
                  bool door_at_start)
{
  paint::Canvas c(length, height, ppm, kPlainPaint);
  freshPaint(c, kPlainPaint, rng);
  if (door_at_start && length > 3.0)
  {
    // A flush door painted like the wall, with a kick plate and a handle.
    c.fill(0.6, 0.0, 1.55, 2.1, kPlainPaint * 0.93);
    c.frame(0.55, 0.0, 1.6, 2.15, 0.05, kPlainPaint * 0.8);
    c.fill(0.6, 0.0, 1.55, 0.25, cv::Scalar(150, 152, 155));
    c.fill(1.38, 1.0, 1.5, 1.04, cv::Scalar(120, 120, 124));
  }
  else if (length > 3.0)
  {
    paint::extinguisher(c, length - 0.8);
  }
  finishWall(c, length, photos, 0.6);
  return c.image();
}

/// A wall in the unlit gallery: nearly black, two faintly lit vitrines.
cv::Mat darkWall(double length, double height, double ppm, const PhotoLibrary& photos, cv::RNG& rng)
{
  paint::Canvas c(length, height, ppm, kDarkPaint);
  paint::plaster(c, cv::Rect2d(0.0, 0.0, length, height), kDarkPaint, rng);
  for (double u = rng.uniform(1.5, 3.0); u < length - 2.0; u += rng.uniform(5.0, 8.0))
  {
    c.fill(u, 0.9, u + 1.2, 1.7, cv::Scalar(34, 38, 42));
    c.photo(u + 0.1, 1.0, u + 1.1, 1.6, photos.get(kFig), cv::Rect2d(0.3, 0.3, 0.4, 0.4), 0.12);
  }
  c.fill(0.0, 0.0, length, 0.12, kDarkPaint * 0.7);
  paint::photoGrit(c, photos.get(kPattern), 0.4);
  return c.image();
}

/// Windows from 0.9 m to 2.4 m showing a landscape outside, between stretches of wall.
cv::Mat windowWall(double length, double height, const cv::Scalar& colour, double ppm, const PhotoLibrary& photos,
                   cv::RNG& rng)
{
  paint::Canvas c(length, height, ppm, colour);
  paint::plaster(c, cv::Rect2d(0.0, 0.0, length, height), colour, rng);
  const char* views[] = { kPicos, kAitzgorri, kSunset };
  for (double u = rng.uniform(0.5, 1.0); u < length - 1.6; u += rng.uniform(2.2, 3.0))
  {
    paint::WindowLook look;
    look.frame = cv::Scalar(70, 72, 74);
    look.mullion_cols = 2;
    look.view = true;
    look.crop = 0.7;
    if (rng.uniform(0.0, 1.0) < 0.3)
      look.blinds = rng.uniform(0.1, 0.3);
    paint::window(c, u, 0.9, 1.5, 1.5, look, photos.get(views[rng.uniform(0, 3)]), rng);
  }
  finishWall(c, length, photos, 1.0);
  return c.image();
}

/// The west corridor's inner wall: timber boards from a photograph, with exhibition posters.
cv::Mat timberWall(double length, double height, double ppm, const PhotoLibrary& photos, cv::RNG& rng)
{
  paint::Canvas c(length, height, ppm, cv::Scalar(120, 140, 160));
  paint::timberCladding(c, cv::Rect2d(0.0, 0.0, length, height), region(photos.get(kFriends), kPlanks),
                        cv::Scalar(128, 128, 128), rng);
  const char* captions[] = { "LANDSCAPES", "NEW ACQUISITIONS", "PHOTOGRAPHY", "FAMILY SUNDAY" };
  int k = 0;
  for (double u = rng.uniform(1.0, 2.0); u < length - 1.5; u += rng.uniform(3.0, 4.5), ++k)
    paint::poster(c, u, 1.0, 0.9, 1.25, photos.get(kPaintings[rng.uniform(0, kPaintingCount)]),
                  cv::Rect2d(0.1, 0.1, 0.8, 0.8), captions[k % 4], cv::Scalar(25, 25, 25));
  finishWall(c, length, photos, 1.0);
  return c.image();
}

/**
 * One side of the atrium, 14 m long and 7 m tall, with the opening (given in keep_out) in its
 * middle: stone panels, a sign over the opening, two large pictures and a banner.
 */
cv::Mat atriumWall(double length, const std::string& sign, const std::string& banner, const KeepOut& keep_out,
                   double ppm, const PhotoLibrary& photos, cv::RNG& rng)
{
  paint::Canvas c(length, kAtriumHeight, ppm, kStone);
  paint::concretePanels(c, cv::Rect2d(0.0, 0.0, length, kAtriumHeight), kStone, 2.0, 1.75, rng);
  for (const auto& [u0, u1] : keep_out)
  {
    c.frame(u0 - 0.15, 0.0, u1 + 0.15, kDoorHeight + 0.15, 0.15, kStone * 0.6);  // architrave
    paint::sign(c, 0.5 * (u0 + u1), kDoorHeight + 0.6, sign, 0.22, cv::Scalar(40, 40, 40), cv::Scalar(235, 235, 235));
  }
  const char* big[] = { kPicos, kLife, kSunset, kAitzgorri, kSeeding, kDragonfly };
  for (double side : { 0.22, 0.78 })
  {
    const double w = rng.uniform(2.2, 2.8);
    const double u = side * length - 0.5 * w;
    if (clear(u, u + w, keep_out))
      framedPicture(c, u, 2.6, w, photos.get(big[rng.uniform(0, 6)]), cv::Scalar(30, 30, 32), false, rng);
  }
  if (!banner.empty())
    paint::sign(c, 0.5 * length, 5.6, banner, 0.5, cv::Scalar(30, 60, 150), cv::Scalar(240, 240, 240));
  finishWall(c, length, photos, 2.0);
  return c.image();
}

/// Offsets an open polyline by `d` metres to the left, with mitred joins.
std::vector<cv::Point2d> offsetPolyline(const std::vector<cv::Point2d>& pts, double d)
{
  const auto leftNormal = [](const cv::Point2d& a, const cv::Point2d& b) {
    const cv::Point2d t = (b - a) / cv::norm(b - a);
    return cv::Point2d(-t.y, t.x);
  };
  std::vector<cv::Point2d> out;
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    if (i == 0)
      out.push_back(pts[0] + d * leftNormal(pts[0], pts[1]));
    else if (i + 1 == pts.size())
      out.push_back(pts[i] + d * leftNormal(pts[i - 1], pts[i]));
    else
    {
      const cv::Point2d n1 = leftNormal(pts[i - 1], pts[i]);
      const cv::Point2d n2 = leftNormal(pts[i], pts[i + 1]);
      out.push_back(pts[i] + d * (n1 + n2) / (1.0 + n1.dot(n2)));
    }
  }
  return out;
}

/// Builds the museum, room by room.
class MuseumBuilder
{
public:
  explicit MuseumBuilder(WorldBuilder& b) : b_(b), w_(b.world()), photos_(b.photos()) {}

  void build()
  {
    w_.outdoor = false;
    w_.camera_height = kCameraHeight;
    w_.nominal_speed = kSpeed;
    w_.max_lateral_offset = kMaxLateralOffset;
    w_.route = Route::fromCorners(kCorners, kCornerRadius);
    w_.haze_distance = 0.0;
    w_.sky_texture = -1;
    w_.sensor.shot_noise = 6.0;
    w_.sensor.cameras = 5;  // a Ladybug-like ring of five cameras
    w_.sensor.vignetting = 0.22;
    w_.sensor.vertical_vignetting = 0.15;
    w_.sensor.jpeg_quality = 72;
    floors();
    ceilings();
    atrium();
    corridors();
    galleries();
    furniture();
    walkers();
    const Route& r = w_.route;
    w_.dark_stretches.emplace_back(r.nearestArcLength({ kDarkX, kSouthY }),
                                   r.nearestArcLength({ kCorners[0].x, -kWestHalf }));
    w_.plain_stretches.emplace_back(r.nearestArcLength({ kAtriumHalf + 1.0, 0.0 }),
                                    r.nearestArcLength({ kServiceX1 - 1.0, 0.0 }));
    w_.plain_stretches.emplace_back(r.nearestArcLength({ 0.0, -kAtriumHalf - 1.0 }),
                                    r.nearestArcLength({ 0.0, kSouthY + kGalleryHalf + 1.0 }));
    const Pose2D a{ 0.5 * (kTwinX0 + kTwinX1), kNorthY, M_PI };
    const Pose2D b{ a.x + kTwinShift.x, a.y + kTwinShift.y, M_PI };
    w_.alias_pairs.push_back({ a, b, "identical sections of the north and south galleries" });
  }

private:
  double ppm() const { return b_.ppm(kWallPpm); }

  /// A wall texture from a painter (wrapping in u, so that pieces of one wall continue it).
  int texture(const cv::Mat& image, double ppm) { return b_.addTexture(image, ppm, true, false); }

  /**
   * The wall p -> q, its front towards `inside`, `height` tall, painted by `painter`; openings
   * (centre on the line, width) leave a gap below `lintel_z` with the wall's texture above it.
   */
  void run(cv::Point2d p, cv::Point2d q, const cv::Point2d& inside, double height, const Painter& painter,
           const std::vector<std::pair<cv::Point2d, double>>& openings = {}, double lintel_z = kCorridorHeight,
           double texture_ppm = 0.0)
  {
    const cv::Point2d d = q - p;
    if (cv::Point2d(d.y, -d.x).dot(inside - p) < 0.0)
      std::swap(p, q);
    const double len = cv::norm(q - p);
    const cv::Point2d dir = (q - p) / len;
    KeepOut gaps;
    for (const auto& [centre, width] : openings)
    {
      const double t = (centre - p).dot(dir);
      gaps.emplace_back(std::max(0.0, t - 0.5 * width), std::min(len, t + 0.5 * width));
    }
    std::sort(gaps.begin(), gaps.end());
    const int tex = texture(painter(len, gaps), texture_ppm > 0.0 ? texture_ppm : ppm());
    double t = 0.0;
    for (const auto& [g0, g1] : gaps)
    {
      if (g0 > t)
        b_.wall(p + t * dir, p + g0 * dir, 0.0, height, tex, t, false);
      b_.wall(p + g0 * dir, p + g1 * dir, lintel_z, height, tex, g0, false);
      t = g1;
    }
    if (t < len)
      b_.wall(p + t * dir, q, 0.0, height, tex, t, false);
  }

  Painter gallery(const cv::Scalar& colour, const std::string& purpose)
  {
    return [this, colour, purpose](double len, const KeepOut& keep) {
      cv::RNG rng = b_.rng(purpose);
      return galleryWall(len, kGalleryHeight, colour, keep, ppm(), photos_, rng);
    };
  }
  Painter plain(double height, bool door, const std::string& purpose)
  {
    return [this, height, door, purpose](double len, const KeepOut&) {
      cv::RNG rng = b_.rng(purpose);
      return plainWall(len, height, ppm(), photos_, rng, door);
    };
  }
  Painter dark(const std::string& purpose)
  {
    return [this, purpose](double len, const KeepOut&) {
      cv::RNG rng = b_.rng(purpose);
      return darkWall(len, kGalleryHeight, ppm(), photos_, rng);
    };
  }

  void floors()
  {
    const double fppm = b_.ppm(kFloorPpm);
    cv::RNG rng = b_.rng("floors");
    const int concrete = b_.addTexture(paint::photoTile(photos_.get(kFig), cv::Rect2d(0.0, 0.58, 0.16, 0.38),
                                                        kFloorTile, fppm, cv::Scalar(135, 135, 135)),
                                       fppm, true, true);
    const int cork = b_.addTexture(paint::photoTile(photos_.get(kWine), cv::Rect2d(0.84, 0.64, 0.15, 0.2), kFloorTile,
                                                    fppm, cv::Scalar(120, 122, 125)),
                                   fppm, true, true);
    const int boards =
        b_.addTexture(paint::photoTile(photos_.get(kFriends), kBoards, kFloorTile, fppm, cv::Scalar(110, 122, 140)),
                      fppm, true, true);
    const int lino = b_.addTexture(
        paint::floorTiles(kFloorTile, 0.5, fppm, cv::Scalar(150, 156, 160), cv::Scalar(147, 153, 157), rng), fppm, true,
        true);
    const int dark = b_.addTexture(paint::darkConcrete(kFloorTile, kFloorTile, fppm, 20.0, rng), fppm, true, true);
    const int m_lino = b_.addGroundMaterial(lino);
    const int m_concrete = b_.addGroundMaterial(concrete);
    const int m_cork = b_.addGroundMaterial(cork);
    const int m_boards = b_.addGroundMaterial(boards);
    const int m_dark = b_.addGroundMaterial(dark);
    b_.initGround(cv::Rect2d(-26.0, -23.0, 50.0, 44.0), 0.05, m_lino);
    b_.groundRect(cv::Rect2d(-kAtriumHalf, -kAtriumHalf, 2 * kAtriumHalf, 2 * kAtriumHalf), m_concrete);
    std::vector<cv::Point2d> outline = galleryLeft();
    const std::vector<cv::Point2d> right = galleryRight();
    outline.insert(outline.end(), right.rbegin(), right.rend());
    b_.groundPolygon(outline, m_cork);
    b_.groundRect(cv::Rect2d(kDarkX, kSouthY - kGalleryHalf, kSouthEndX - kDarkX, 2 * kGalleryHalf), m_cork);
    b_.groundRect(cv::Rect2d(kDarkX0, kSouthY - kGalleryHalf, kDarkX - kDarkX0, kWestHalf - kSouthY + kGalleryHalf),
                  m_dark);
    b_.groundRect(cv::Rect2d(kDarkX, -kWestHalf, -kAtriumHalf - kDarkX, 2 * kWestHalf), m_boards);
  }

  /// The east and north galleries' centre line, from the east gallery's south end to the north
  /// gallery's west end.
  static std::vector<cv::Point2d> galleryLine()
  {
    return { { kCorners[1].x, -kServiceHalf }, kCorners[2], kCorners[3], { kNorthEndX, kNorthY } };
  }
  static std::vector<cv::Point2d> galleryLeft() { return offsetPolyline(galleryLine(), kGalleryHalf); }
  static std::vector<cv::Point2d> galleryRight() { return offsetPolyline(galleryLine(), -kGalleryHalf); }

  void ceiling(const cv::Rect2d& r, double height, int tex, const cv::Point2d& origin = { 0.0, 0.0 })
  {
    CeilingRegion c;
    c.rect = r;
    c.height = height;
    c.texture = tex;
    c.origin = origin;
    w_.ceilings.push_back(c);
  }

  void ceilings()
  {
    const double cppm = b_.ppm(kCeilingPpm);
    cv::RNG rng = b_.rng("ceilings");
    // Bare painted ceiling over the plain corridors: faint blotches, nothing else.
    paint::Canvas bare_c(4.0, 4.0, cppm, cv::Scalar(228, 230, 231));
    freshPaint(bare_c, cv::Scalar(228, 230, 231), rng);
    const int bare = b_.addTexture(bare_c.image(), cppm, true, true);
    const int tiles = b_.addTexture(paint::ceilingTiles(3.6, 2.4, cppm, true, rng), cppm, true, true);
    // Gallery ceiling: white, two lighting tracks along x with spotlights.
    paint::Canvas g(kGalleryCeilingU, kGalleryCeilingV, cppm, cv::Scalar(236, 238, 238));
    for (double v : { 0.5, 1.5 })
    {
      g.fill(0.0, v - 0.03, kGalleryCeilingU, v + 0.03, cv::Scalar(50, 50, 52));
      for (double u = 0.375; u < kGalleryCeilingU; u += 0.75)
        g.disc(u, v, 0.07, cv::Scalar(40, 40, 42));
    }
    const int gallery = b_.addTexture(g.image(), cppm, true, true);
    const int dark = b_.addTexture(paint::darkConcrete(4.0, 4.0, cppm, 16.0, rng), cppm, true, true);
    // The atrium's glazed roof: the sky photograph behind steel glazing bars every 1.75 m.
    const double sppm = b_.ppm(kSkylightPpm);
    const double side = 2 * kAtriumHalf;
    paint::Canvas roof(side, side, sppm, cv::Scalar(200, 200, 200));
    roof.photo(0.0, 0.0, side, side, photos_.get(kBridge), cv::Rect2d(0.05, 0.0, 0.5, 0.6));
    for (double x = 0.0; x <= side + 1e-6; x += 1.75)
    {
      roof.fill(x - 0.06, 0.0, x + 0.06, side, cv::Scalar(85, 88, 90));
      roof.fill(0.0, x - 0.06, side, x + 0.06, cv::Scalar(85, 88, 90));
    }
    const int skylight = b_.addTexture(roof.image(), sppm, false, false);

    ceiling({ -kAtriumHalf, -kAtriumHalf, side, side }, kAtriumHeight, skylight, { -kAtriumHalf, -kAtriumHalf });
    ceiling({ kAtriumHalf, -kServiceHalf, kServiceX1 - kAtriumHalf, 2 * kServiceHalf }, kCorridorHeight, bare);
    ceiling({ -kSouthHalf, kSouthY + kGalleryHalf, 2 * kSouthHalf, -kAtriumHalf - kSouthY - kGalleryHalf },
            kCorridorHeight, bare);
    ceiling({ -kNorthArmHalf, kAtriumHalf, 2 * kNorthArmHalf, kNorthY - kGalleryHalf - kAtriumHalf }, kCorridorHeight,
            tiles);
    ceiling({ kDarkX, -kWestHalf, -kAtriumHalf - kDarkX, 2 * kWestHalf }, kCorridorHeight, tiles);
    // Galleries: rectangles covering the east gallery, its bend and the north gallery.
    ceiling({ kServiceX1, -kServiceHalf, 6.0, kNorthY + kGalleryHalf + 2.0 + kServiceHalf }, kGalleryHeight, gallery);
    ceiling({ kNorthEndX, kNorthY - kGalleryHalf, kServiceX1 - kNorthEndX, 2 * kGalleryHalf + 2.0 }, kGalleryHeight,
            gallery);
    ceiling({ 13.0, 10.0, kServiceX1 - 13.0, 5.0 }, kGalleryHeight, gallery);
    ceiling({ kDarkX, kSouthY - kGalleryHalf, kSouthEndX - kDarkX, 2 * kGalleryHalf }, kGalleryHeight, gallery);
    ceiling({ kDarkX0, kSouthY - kGalleryHalf, kDarkX - kDarkX0, kWestHalf - kSouthY + kGalleryHalf }, kGalleryHeight,
            dark);
  }

  void atrium()
  {
    const double appm = b_.ppm(kAtriumPpm);
    const double h = kAtriumHalf;
    const cv::Point2d in(0.0, 0.0);
    const auto side = [&](const std::string& sign, const std::string& banner, const std::string& purpose) {
      return Painter([this, sign, banner, purpose, appm](double len, const KeepOut& keep) {
        cv::RNG rng = b_.rng(purpose);
        return atriumWall(len, sign, banner, keep, appm, photos_, rng);
      });
    };
    run({ -h, -h }, { h, -h }, in, kAtriumHeight, side("SOUTH GALLERY", "", "atrium south"),
        { { { 0.0, -h }, 2 * kSouthHalf } }, kDoorHeight, appm);
    run({ h, -h }, { h, h }, in, kAtriumHeight, side("EAST WING", "MUSEUM OF LANDSCAPES", "atrium east"),
        { { { h, 0.0 }, 2 * kServiceHalf } }, kDoorHeight, appm);
    run({ h, h }, { -h, h }, in, kAtriumHeight, side("NORTH GALLERY", "", "atrium north"),
        { { { 0.0, h }, 2 * kNorthArmHalf } }, kDoorHeight, appm);
    run({ -h, h }, { -h, -h }, in, kAtriumHeight, side("WEST WING", "PHOTOGRAPHY", "atrium west"),
        { { { -h, 0.0 }, 2 * kWestHalf } }, kDoorHeight, appm);
  }

  void corridors()
  {
    // Service corridor (east): plain on both sides.
    const double x0 = kAtriumHalf;
    run({ x0, kServiceHalf }, { kServiceX1, kServiceHalf }, { 12.0, 0.0 }, kCorridorHeight,
        plain(kCorridorHeight, true, "service north"));
    run({ x0, -kServiceHalf }, { kServiceX1, -kServiceHalf }, { 12.0, 0.0 }, kCorridorHeight,
        plain(kCorridorHeight, false, "service south"));
    // South corridor: plain, narrow.
    const double y0 = -kAtriumHalf;
    const double y1 = kSouthY + kGalleryHalf;
    run({ kSouthHalf, y0 }, { kSouthHalf, y1 }, { 0.0, -12.0 }, kCorridorHeight,
        plain(kCorridorHeight, true, "south corridor east"));
    run({ -kSouthHalf, y0 }, { -kSouthHalf, y1 }, { 0.0, -12.0 }, kCorridorHeight,
        plain(kCorridorHeight, false, "south corridor west"));
    // North arm: windows onto a courtyard to the east, posters to the west.
    const double n1 = kNorthY - kGalleryHalf;
    run({ kNorthArmHalf, kAtriumHalf }, { kNorthArmHalf, n1 }, { 0.0, 11.0 }, kCorridorHeight,
        [this](double len, const KeepOut&) {
          cv::RNG rng = b_.rng("north arm east");
          return windowWall(len, kCorridorHeight, cv::Scalar(190, 200, 210), ppm(), photos_, rng);
        });
    run({ -kNorthArmHalf, kAtriumHalf }, { -kNorthArmHalf, n1 }, { 0.0, 11.0 }, kCorridorHeight,
        [this](double len, const KeepOut&) {
          cv::RNG rng = b_.rng("north arm west");
          return timberWall(len, kCorridorHeight, ppm(), photos_, rng);
        });
    // West corridor: windows to the north, timber and posters to the south.
    run({ kDarkX, kWestHalf }, { -kAtriumHalf, kWestHalf }, { -13.0, 0.0 }, kCorridorHeight,
        [this](double len, const KeepOut&) {
          cv::RNG rng = b_.rng("west corridor north");
          return windowWall(len, kCorridorHeight, cv::Scalar(170, 196, 214), ppm(), photos_, rng);
        });
    run({ kDarkX, -kWestHalf }, { -kAtriumHalf, -kWestHalf }, { -13.0, 0.0 }, kCorridorHeight,
        [this](double len, const KeepOut&) {
          cv::RNG rng = b_.rng("west corridor south");
          return timberWall(len, kCorridorHeight, ppm(), photos_, rng);
        });
  }

  void galleries()
  {
    const std::vector<cv::Point2d> left = galleryLeft();    // (18,-1.5) (18,11.2) (14.2,15) (-2,15)
    const std::vector<cv::Point2d> right = galleryRight();  // (22,-1.5) (22,12.8) (15.8,19) (-2,19)
    const cv::Point2d east_in(kCorners[1].x, 6.0);
    const cv::Point2d north_in(6.0, kNorthY);
    const cv::Point2d bend_in = 0.5 * (kCorners[2] + kCorners[3]);
    const double lo = kNorthY - kGalleryHalf;  // the north gallery's south wall
    const double hi = kNorthY + kGalleryHalf;

    // The twin sections first (A in the north gallery), then their copies (B in the south one).
    const std::size_t first = w_.walls.size();
    run({ kTwinX0, lo }, { kTwinX1, lo }, north_in, kGalleryHeight, gallery(kGalleryGreen, "twin south wall"));
    run({ kTwinX0, hi }, { kTwinX1, hi }, north_in, kGalleryHeight, gallery(kGalleryGreen, "twin north wall"));
    b_.translatedCopy(first, kTwinShift);

    // East gallery (red): its west wall opens onto the service corridor.
    run(left[0], left[1], east_in, kGalleryHeight, gallery(kGalleryRed, "east gallery west"),
        { { { kServiceX1, 0.0 }, 2 * kServiceHalf } });
    run(right[0], right[1], east_in, kGalleryHeight, gallery(kGalleryRed, "east gallery east"));
    run({ kServiceX1, -kServiceHalf }, right[0], east_in, kGalleryHeight, gallery(kGalleryRed, "east gallery end"));
    // The bend (red).
    run(left[1], left[2], bend_in, kGalleryHeight, gallery(kGalleryRed, "bend inner"));
    run(right[1], right[2], bend_in, kGalleryHeight, gallery(kGalleryRed, "bend outer"));
    // North gallery (green) outside the twin section; its south wall opens onto the north arm.
    run(left[2], { kTwinX1, lo }, north_in, kGalleryHeight, gallery(kGalleryGreen, "north gallery south east"));
    run({ kTwinX0, lo }, left[3], north_in, kGalleryHeight, gallery(kGalleryGreen, "north gallery south west"),
        { { { 0.0, lo }, 2 * kNorthArmHalf } });
    run(right[2], { kTwinX1, hi }, north_in, kGalleryHeight, gallery(kGalleryGreen, "north gallery north east"));
    run({ kTwinX0, hi }, right[3], north_in, kGalleryHeight, gallery(kGalleryGreen, "north gallery north west"));
    run(left[3], right[3], north_in, kGalleryHeight, gallery(kGalleryBlue, "north gallery end"));

    // South gallery (green like its twin section) outside section B; its north wall opens onto
    // the south corridor.
    const cv::Point2d south_in(-9.0, kSouthY);
    const double s_lo = kSouthY - kGalleryHalf;
    const double s_hi = kSouthY + kGalleryHalf;
    const double bx0 = kTwinX0 + kTwinShift.x;  // -16
    const double bx1 = kTwinX1 + kTwinShift.x;  // -5
    run({ bx1, s_hi }, { kSouthEndX, s_hi }, south_in, kGalleryHeight,
        gallery(kGalleryGreen, "south gallery north east"), { { { 0.0, s_hi }, 2 * kSouthHalf } });
    run({ kDarkX, s_hi }, { bx0, s_hi }, south_in, kGalleryHeight, gallery(kGalleryGreen, "south gallery north west"));
    run({ bx1, s_lo }, { kSouthEndX, s_lo }, south_in, kGalleryHeight,
        gallery(kGalleryGreen, "south gallery south east"));
    run({ kDarkX, s_lo }, { bx0, s_lo }, south_in, kGalleryHeight, gallery(kGalleryGreen, "south gallery south west"));
    run({ kSouthEndX, s_lo }, { kSouthEndX, s_hi }, south_in, kGalleryHeight,
        gallery(kGalleryBlue, "south gallery end"));

    // The dark gallery: lights off, x in [-24, -20] from the south gallery to the west corridor.
    const cv::Point2d dark_in(kCorners[0].x, -9.0);
    run({ kDarkX0, s_lo }, { kDarkX, s_lo }, dark_in, kGalleryHeight, dark("dark south"));
    run({ kDarkX0, s_lo }, { kDarkX0, kWestHalf }, dark_in, kGalleryHeight, dark("dark west"));
    run({ kDarkX0, kWestHalf }, { kDarkX, kWestHalf }, dark_in, kGalleryHeight, dark("dark north"));
    run({ kDarkX, s_hi }, { kDarkX, kWestHalf }, dark_in, kGalleryHeight, dark("dark east"),
        { { { kDarkX, 0.0 }, 2 * kWestHalf } });
    // Lintels where the lit rooms meet the dark gallery: a lit face outside, a dark one inside.
    lintel({ kDarkX + 0.05, s_lo }, { kDarkX + 0.05, s_hi }, south_in, "LIGHT-SENSITIVE TEXTILES", false);
    lintel({ kDarkX, s_lo }, { kDarkX, s_hi }, dark_in, "", true);
    lintel({ kDarkX + 0.05, -kWestHalf }, { kDarkX + 0.05, kWestHalf }, { -13.0, 0.0 }, "TEXTILES", false);
  }

  /// A lintel from kCorridorHeight to the gallery ceiling across an opening.
  void lintel(const cv::Point2d& p, const cv::Point2d& q, const cv::Point2d& inside, const std::string& text,
              bool unlit)
  {
    const double len = cv::norm(q - p);
    const double h = kGalleryHeight;
    paint::Canvas c(len, h, ppm(), unlit ? kDarkPaint : kPlainPaint);
    c.fill(0.0, kCorridorHeight, len, kCorridorHeight + 0.06, unlit ? kDarkPaint * 0.7 : kSkirting);
    if (!text.empty())
      paint::sign(c, 0.5 * len, kCorridorHeight + 0.45, text, 0.13, cv::Scalar(30, 30, 30), cv::Scalar(230, 230, 230));
    const int tex = b_.addTexture(c.image(), ppm(), false, false);
    cv::Point2d a = p;
    cv::Point2d b = q;
    const cv::Point2d d = b - a;
    if (cv::Point2d(d.y, -d.x).dot(inside - a) < 0.0)
      std::swap(a, b);
    b_.wall(a, b, kCorridorHeight, h, tex, 0.0, false);
  }

  /// Display plinths with vitrines and potted plants in the atrium's four quadrants.
  void furniture()
  {
    const double wppm = ppm();
    for (int k = 0; k < 4; ++k)
    {
      cv::RNG rng = b_.rng("vitrine " + std::to_string(k));
      constexpr double kSide = 0.8;
      constexpr double kHeight = 1.6;
      paint::Canvas c(kSide, kHeight, wppm, cv::Scalar(232, 234, 235));
      paint::plaster(c, cv::Rect2d(0.0, 0.0, kSide, 0.95), cv::Scalar(232, 234, 235), rng);
      c.fill(0.0, 0.95, kSide, kHeight, cv::Scalar(60, 62, 64));
      c.photo(0.04, 0.98, kSide - 0.04, kHeight - 0.04, photos_.get(k % 2 ? kFig : kClock),
              cv::Rect2d(rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.4), 0.5, 0.5), 0.85);
      c.frame(0.0, 0.95, kSide, kHeight, 0.02, cv::Scalar(170, 172, 175));
      const int tex = b_.addTexture(c.image(), wppm, false, false);
      const double cx = (k % 2 ? 1.0 : -1.0) * 3.5;
      const double cy = (k / 2 ? 1.0 : -1.0) * 3.5;
      const double hs = 0.5 * kSide;
      b_.polygon({ { cx - hs, cy - hs }, { cx + hs, cy - hs }, { cx + hs, cy + hs }, { cx - hs, cy + hs } }, 0.0,
                 kHeight, { tex, tex, tex, tex }, false);
    }
    const double sppm = b_.ppm(kSpritePpm);
    for (int k = 0; k < 4; ++k)
    {
      cv::RNG rng = b_.rng("plant " + std::to_string(k));
      const double width = rng.uniform(1.0, 1.4);
      const double height = rng.uniform(2.0, 2.6);
      const int tex = b_.addTexture(
          paint::tree(width, height, sppm, photos_.get(kDragonfly), region(photos_.get(kFriends), kBoards), rng), sppm,
          false, false);
      const double x = (k % 2 ? 1.0 : -1.0) * 6.0;
      const double y = (k / 2 ? 1.0 : -1.0) * 6.0;
      b_.sprite({ x, y }, width, height, tex);
    }
  }

  void walkers()
  {
    const double wppm = b_.ppm(kPersonPpm);
    const char* tops[] = { kBrushes, kFig, kSeeding, kFree, kPattern };
    const char* bottoms[] = { kWine, kFriends, kClock };
    struct Path
    {
      cv::Point2d p0, p1;
    };
    const Path paths[] = {
      { { -5.5, 2.8 }, { 5.5, 2.8 } },        // across the atrium
      { { -2.8, -5.5 }, { -2.8, 5.5 } },      // across the atrium, crossing the route
      { { 19.0, 2.5 }, { 19.0, 10.5 } },      // east gallery
      { { 12.0, 18.2 }, { -1.0, 18.2 } },     // north gallery
      { { -3.0, -20.2 }, { -18.0, -20.2 } },  // south gallery
      { { -18.0, -0.8 }, { -8.0, -0.8 } },    // west corridor
    };
    cv::RNG rng = b_.rng("walkers");
    int k = 0;
    for (const Path& p : paths)
    {
      cv::RNG look = b_.rng("walker " + std::to_string(k));
      const double height = look.uniform(1.55, 1.9);
      const int tex =
          b_.addTexture(paint::person(0.58, height, wppm, photos_.get(tops[k % 5]), photos_.get(bottoms[k % 3]), look),
                        wppm, false, false);
      b_.walker(p.p0, p.p1, rng.uniform(0.6, 1.1), rng.uniform(0.0, 60.0), 0.58, height, tex);
      ++k;
    }
  }

  WorldBuilder& b_;
  World& w_;
  const PhotoLibrary& photos_;
};
}  // namespace

PhotoPackage museumPhotos()
{
  PhotoPackage p{ kPackage, kPhotoDir, {} };
  for (const char* stem : kAllPhotos)
    p.files.push_back(std::string(stem) + ".jpg");
  return p;
}

void buildMuseum(WorldBuilder& builder)
{
  MuseumBuilder(builder).build();
}

}  // namespace synth
}  // namespace omni_topo_slam
