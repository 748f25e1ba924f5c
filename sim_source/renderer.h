// SPDX-License-Identifier: Apache-2.0
// Headless EGL/GLES renderer that ray-casts planar targets into exact, anti-aliased camera images.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "capture/frame.h"
#include "common/camera_model.h"
#include "common/pose.h"
#include "common/tag_layout.h"

namespace edgetrack {

/// What is printed on a target: each kind has its own pattern struct in SceneTarget.
enum class PatternKind : uint8_t {
  kCheckerboard = 1,  ///< SceneTarget::board
  kAprilTag = 2,      ///< SceneTarget::tag
};

/// A printed checkerboard in the board frame the tracker uses:
///  - square (i, j), i = 0..squaresX-1 along board x, j = 0..squaresY-1 along board y, occupies
///    x in [(i-1)s, i s], y in [(j-1)s, j s] (s = squareSizeM);
///  - the origin is the inner corner shared by squares (0,0) and (1,1); inner corners lie at
///    (i s, j s), i = 0..squaresX-2, j = 0..squaresY-2;
///  - square (i, j) is black when i + j is even, so square (0,0) is black;
///  - z = x cross y points into the board; the printed face is the z = 0 plane seen from -z.
/// A white margin of marginM surrounds the squares on all four sides.
struct CheckerboardPattern {
  int squaresX = 10;           ///< squares along board x (the longer side by convention)
  int squaresY = 7;            ///< squares along board y
  double squareSizeM = 0.005;  ///< metres
  double marginM = 0.005;      ///< metres of white around the squares
};

/// nullptr if the pattern can be rendered and tracked, else a static message naming the bad field.
/// Allocation-free, so render() can check every frame.
const char* checkerboardProblem(const CheckerboardPattern& board);
/// The centre of the printed area (squares plus margin) in the board frame, metres: the natural
/// point for a trajectory to move and rotate the board about.
Eigen::Vector3d checkerboardCentreM(const CheckerboardPattern& board);

/// An AprilTag printed on a white square of paper, drawn from libapriltag's own bit layout of
/// the family (see TagCodebook), in the tag frame of common/tag_layout.h: origin at the centre of
/// the border square, x along the bit columns, y along the bit rows, z = x cross y into the
/// printed face (the z = 0 plane seen from -z); the border square's corners are at
/// (+-sizeM/2, +-sizeM/2, 0). The paper is the square |x|, |y| <= paperM/2.
///
/// libapriltag reports a detection's corners p[0..3] at these tag-frame corners (checked on
/// rendered images by tests/sim_source/renderer_test.cpp, every family):
///   p[0] = (-s/2, +s/2)   p[1] = (+s/2, +s/2)   p[2] = (+s/2, -s/2)   p[3] = (-s/2, -s/2)
/// (s = sizeM), i.e. for a tag printed upright (x right, y down): bottom-left, bottom-right,
/// top-right, top-left; counter-clockwise as seen in an image with rows going down. Its pixel
/// centres are at (0.5, 0.5): subtract 0.5 from each coordinate to compare with OpenCV.
struct AprilTagPattern {
  TagFamily family = TagFamily::kTag36h11;
  int tagId = 0;        ///< 0 .. tagFamilyIdCount(family)-1; -1: the paper alone (a blank face)
  double sizeM = 0.05;  ///< edge of the border square (libapriltag's tag size), metres
  /// Edge of the white paper square centred on the tag, metres; it must cover all of the ink
  /// (sizeM for most families, 9/5 sizeM for tagStandard41h12, whose data ring lies outside its
  /// border square). Detection needs a white quiet zone: give it a cell or more beyond that.
  double paperM = 0.07;
};

/// nullptr if the tag can be rendered, else a static message naming the bad field.
/// Allocation-free, so render() can check every frame.
const char* aprilTagProblem(const AprilTagPattern& tag);

struct SceneTarget {
  uint16_t id = 0;
  PatternKind kind = PatternKind::kCheckerboard;
  CheckerboardPattern board;  ///< kind == kCheckerboard
  AprilTagPattern tag;        ///< kind == kAprilTag
  /// 0: a free-standing sheet; seen from behind it shows Material::backAlbedo. Otherwise the
  /// target is one face of a convex solid, and every face of that solid carries the same value
  /// and sits next to the others in Scene::targets: a face seen from behind is hidden (the
  /// solid's body is behind it), and the coverages of the solid's faces add up, so a pixel on an
  /// edge between two faces shows both and none of what is behind. appendTaggedObject() sets it.
  uint32_t solid = 0;
  Pose pose;  ///< target frame -> camera frame
};

/// Most planar targets one Scene draws (a tagged cube takes six). The tracker's and a frame's
/// ground truth's capacity is kMaxTargets, which bounds the targets a SimSource may have.
inline constexpr std::size_t kMaxSceneTargets = 32;

enum class BackgroundKind : uint8_t {
  kFlat,         ///< every background pixel is `top`
  kSkyGradient,  ///< `top` at image row 0 blending linearly to `bottom` at the last row
  /// Clutter: overlapping rectangles of random grey between `top` and `bottom`, hard-edged, on
  /// three scales from clutterCellPx down, placed by clutterSeed. Gives the detector the false
  /// edges, corners and T-junctions of a real scene.
  kClutter,
};

/// Linear colours, each channel 0..1 (written to 8 bits without gamma).
struct Background {
  BackgroundKind kind = BackgroundKind::kFlat;
  std::array<float, 3> top{0.5f, 0.5f, 0.5f};
  std::array<float, 3> bottom{0.5f, 0.5f, 0.5f};
  uint32_t clutterSeed = 1;      ///< kClutter: which clutter
  float clutterCellPx = 160.0f;  ///< kClutter: size of the largest rectangles' cells, pixels

  static Background flat(float r, float g, float b);
  /// A pale blue sky fading to a hazy horizon.
  static Background sky();
  /// Grey clutter from 0.1 to 0.85 (linear) with the given seed.
  static Background clutter(uint32_t seed, float cellPx = 160.0f);
};

/// One directional light plus ambient: radiance = albedo * (ambient + diffuse * max(0, cos)).
struct Light {
  /// Direction the light travels, camera frame (need not be unit length). The default lights
  /// along the optical axis, like a ring light on the camera: a board facing the camera gets the
  /// full diffuse term.
  std::array<double, 3> directionCam{0.0, 0.0, 1.0};
  double ambient = 0.3;
  double diffuse = 0.7;
};

/// Reflectances of the printed surfaces, 0..1.
struct Material {
  double blackAlbedo = 0.08;
  double whiteAlbedo = 0.9;
  double backAlbedo = 0.35;  ///< the unprinted back of a target: a dull uniform grey
};

struct RenderSettings {
  /// Sub-pixel samples per axis (1..8) for the pixels within 2.5 px of a checker grid point or an
  /// outline corner. Every other pixel gets one analytic box filter over its whole footprint,
  /// which is exact for flat areas and straight edges; at corners the separable filter is an
  /// approximation once a board is rotated in the image, and each of the N x N sub-footprints
  /// shrinks its error. 2 costs ~1 ms per board; 4 gets costly with many boards.
  int supersamples = 2;
};

/// Everything one frame shows. Plain fixed-size data: building one never allocates.
struct Scene {
  std::array<SceneTarget, kMaxSceneTargets> targets{};
  uint32_t count = 0;  ///< targets[0..count) are drawn
  Background background;
  Light light;
  Material material;
  RenderSettings settings;
};

/// Renders Scenes through one camera with OpenGL ES 3 on a surfaceless EGL display (Mesa's
/// llvmpipe here, so no GPU is needed).
///
/// Every pixel is computed by casting its ray onto each target plane (the inverse homography,
/// computed in double on the CPU per target per frame) and box-filtering the pattern analytically
/// over the pixel's footprint, not by rasterising geometry: a straight edge at sub-pixel position
/// e gives exactly the covered area fraction in its pixels. Pixel centres sit at integer (u, v) as
/// in OpenCV; the pixel (u, v) covers [u-0.5, u+0.5] x [v-0.5, v+0.5]; row 0 is image row 0.
/// Nearer targets occlude farther ones; a target seen from behind shows Material::backAlbedo
/// (a face of a solid seen from behind is hidden instead).
///
/// An AprilTag's cells are axis-aligned squares in its tag frame, so a pixel gets the same
/// analytic filter over the cells its footprint reaches (up to one cell either side; wider
/// footprints, where no detector could read the tag, fade to the tag's mean grey), and the
/// pixels near each cell corner are supersampled like the board's. A scene holding any tag uses
/// a shader variant with the tag code; a scene of boards alone does not pay for it.
///
/// Lens distortion (OpenCV's k1 k2 p1 p2 k3) is rendered per pixel: each pixel's position is
/// undistorted (Newton's method on the forward model, in the shader) into the ray it sees, and its
/// footprint is mapped through the inverse Jacobian of the distortion, so edges land where
/// cv::projectPoints puts them. A camera with distortion gets its own shader variant; a camera
/// without pays nothing for it. The forward model must be invertible over the image (checked in
/// create(): radial distortion that folds back inside the image is refused).
///
/// Threading: the renderer owns an EGL context and makes it current on the calling thread in
/// create(), render() and the destructor. Use it from one thread at a time; the context must not
/// be current on another thread when it is used or destroyed.
class Renderer {
 public:
  /// Creates the EGL display, a GLES 3 context, the shaders and framebuffers sized to `camera`,
  /// and the scratch memory render() needs. Returns nullptr and sets *error (if non-null) on
  /// failure, releasing everything made so far.
  static std::unique_ptr<Renderer> create(const CameraModel& camera, std::string* error);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders `scene` into `out`, camera.width x camera.height pixels of `format` (kGray8 or
  /// kRgb8), rows `strideBytes` apart (>= width * bytes per pixel; bytes past each row's pixels
  /// are left untouched). The caller owns `out`. Allocation-free. Returns 0, -EINVAL for bad
  /// arguments or an invalid scene, -EIO for a GL failure; lastError() then says why.
  int render(const Scene& scene, PixelFormat format, uint8_t* out, int strideBytes);

  /// Why the last failing render() failed; empty after a success. Valid until the next render().
  const char* lastError() const;
  const CameraModel& camera() const;
  /// The GL_RENDERER string, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const char* glRendererName() const;

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace edgetrack
