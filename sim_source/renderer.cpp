// SPDX-License-Identifier: Apache-2.0
// Headless EGL/GLES renderer that ray-casts planar targets into exact, anti-aliased camera images.
#include "sim_source/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <vector>

#include <Eigen/Dense>

#include "sim_source/tag_pattern.h"

// kShader_<file>: the text of each file of sim_source/shaders/ (sim_source/CMakeLists.txt).
#include "sim_source_shaders.inc"

namespace edgetrack {
namespace {

constexpr int kMaxSupersamples = 8;

// OpenCV's distortion of a normalised point (the same model as the shader's, in double).
Eigen::Vector2d distortNormalised(const CameraModel& c, const Eigen::Vector2d& p) {
  const auto& d = c.distortion;
  const double r2 = p.squaredNorm();
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {p.x() * radial + 2.0 * d[2] * p.x() * p.y() + d[3] * (r2 + 2.0 * p.x() * p.x()),
          p.y() * radial + d[2] * (r2 + 2.0 * p.y() * p.y()) + 2.0 * d[3] * p.x() * p.y()};
}

double distortionJacobianDet(const CameraModel& c, const Eigen::Vector2d& p) {
  constexpr double kH = 1e-6;
  const Eigen::Vector2d ex = (distortNormalised(c, p + Eigen::Vector2d(kH, 0)) -
                              distortNormalised(c, p - Eigen::Vector2d(kH, 0))) /
                             (2 * kH);
  const Eigen::Vector2d ey = (distortNormalised(c, p + Eigen::Vector2d(0, kH)) -
                              distortNormalised(c, p - Eigen::Vector2d(0, kH))) /
                             (2 * kH);
  return ex.x() * ey.y() - ex.y() * ey.x();
}

// Why the renderer cannot invert this camera's distortion over its image, or nullptr; sets
// *maxIdealR2 to the largest squared radius (normalised, undistorted) that an image pixel sees.
// The shader inverts the model per pixel by Newton's method: that needs the model one-to-one
// between the optical axis and every image pixel, which a strong radial term breaks (it folds the
// periphery back inwards). Checked on the image border, and along the rays out to it.
const char* distortionFoldsBack(const CameraModel& c, double* maxIdealR2) {
  *maxIdealR2 = 0;
  constexpr int kPerSide = 64;
  for (int k = 0; k < 4 * kPerSide; ++k) {
    const double t = static_cast<double>(k % kPerSide) / kPerSide;
    const int side = k / kPerSide;
    const double u = side == 0   ? t * (c.width - 1)
                     : side == 1 ? c.width - 1.0
                     : side == 2 ? (1 - t) * (c.width - 1)
                                 : 0.0;
    const double v = side == 0   ? 0.0
                     : side == 1 ? t * (c.height - 1)
                     : side == 2 ? c.height - 1.0
                                 : (1 - t) * (c.height - 1);
    const Eigen::Vector2d target((u - c.cx) / c.fx, (v - c.cy) / c.fy);
    Eigen::Vector2d p = target;
    for (int it = 0; it < 50; ++it) {
      constexpr double kH = 1e-7;
      const Eigen::Vector2d f = distortNormalised(c, p) - target;
      Eigen::Matrix2d j;
      j.col(0) = (distortNormalised(c, p + Eigen::Vector2d(kH, 0)) -
                  distortNormalised(c, p - Eigen::Vector2d(kH, 0))) /
                 (2 * kH);
      j.col(1) = (distortNormalised(c, p + Eigen::Vector2d(0, kH)) -
                  distortNormalised(c, p - Eigen::Vector2d(0, kH))) /
                 (2 * kH);
      if (!(std::abs(j.determinant()) > 1e-12)) break;
      p -= j.inverse() * f;
    }
    if (!p.allFinite() || (distortNormalised(c, p) - target).norm() > 1e-9) {
      return "the lens distortion cannot be inverted over the image (Newton's method does not "
             "converge at its border): the coefficients are too strong for this renderer";
    }
    for (int s = 1; s <= 32; ++s) {
      if (!(distortionJacobianDet(c, p * (s / 32.0)) > 0)) {
        return "the lens distortion folds the image back on itself (its Jacobian changes sign "
               "inside the image): not a lens the renderer can invert";
      }
    }
    *maxIdealR2 = std::max(*maxIdealR2, p.squaredNorm());
  }
  return nullptr;
}

// One triangle whose clipped area is the whole viewport: (-1,-1), (3,-1), (-1,3). No vertex
// buffer is needed; the scissor box limits it to the pixels a pass must shade.
// sim_source/shaders/fullscreen.vert, embedded at build time (sim_source/CMakeLists.txt).
constexpr const char* kFullScreenVertexShader = kShader_fullscreen_vert;

// One point sprite per place where the separable filter is only approximate: every grid point of
// the squares (inner corners, and where square edges meet the squares' border) or of a tag's
// cells, and the four corners of the outline. Vertex i < cols * rows is grid point
// (i % cols, i / cols) + uPointOrigin.
// sim_source/shaders/corner.vert, embedded at build time (sim_source/CMakeLists.txt).
constexpr const char* kCornerVertexShader = kShader_corner_vert;

// Compiled three times: BACKGROUND (the background alone), SCENE (one analytic evaluation per
// pixel) and REFINE (supersampled, for the corner sprites); SCENE and REFINE again with TAGS for
// scenes that hold tags.
//
// llvmpipe runs both sides of every branch under a lane mask and leaves a loop only when all
// lanes are done, so the cost is what the code contains, not what it takes: the target loop is
// a do-while (no extra masked pass at the end) and supersampling lives in its own program.
//
// Board coordinates are in units of squares, so square edges sit at integers and the checker is
// black where floor(x) + floor(y) is even (square (i, j) spans (i-1, i] x (j-1, j]). Tag
// coordinates are in units of cells with the grid's first corner at 0, so cell (col, row) spans
// [col, col+1) x [row, row+1).
static_assert(kMaxSceneTargets == 32, "the fragment shader's kMaxTargets must match");
// sim_source/shaders/board.frag, embedded at build time (sim_source/CMakeLists.txt).
constexpr const char* kFragmentShader = kShader_board_frag;

// EGL displays are process-wide and eglTerminate is not reference counted, so two renderers
// sharing the display must not terminate it under each other. This is the one piece of module
// state, and it mirrors state EGL already keeps globally.
std::mutex gDisplayMutex;
int gDisplayUsers = 0;

void setError(std::string* error, const char* format, ...) __attribute__((format(printf, 2, 3)));
void setError(std::string* error, const char* format, ...) {
  if (error == nullptr) return;
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof(buffer), format, args);
  va_end(args);
  *error = buffer;
}

// A reference to the initialised surfaceless display.
class DisplayRef {
 public:
  DisplayRef() = default;
  DisplayRef(const DisplayRef&) = delete;
  DisplayRef& operator=(const DisplayRef&) = delete;
  ~DisplayRef() {
    if (display_ == EGL_NO_DISPLAY) return;
    std::lock_guard lock(gDisplayMutex);
    if (--gDisplayUsers == 0) eglTerminate(display_);
  }

  bool acquire(std::string* error) {
    const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (clientExtensions == nullptr ||
        std::strstr(clientExtensions, "EGL_MESA_platform_surfaceless") == nullptr) {
      setError(error, "EGL has no EGL_MESA_platform_surfaceless (client extensions: %s)",
               clientExtensions != nullptr ? clientExtensions : "none");
      return false;
    }
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (getPlatformDisplay == nullptr) {
      setError(error, "eglGetPlatformDisplayEXT is not available");
      return false;
    }
    EGLDisplay display =
        getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) {
      setError(error, "eglGetPlatformDisplayEXT(surfaceless) failed: EGL error 0x%x",
               eglGetError());
      return false;
    }
    std::lock_guard lock(gDisplayMutex);
    if (gDisplayUsers == 0) {
      EGLint major = 0;
      EGLint minor = 0;
      if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
        setError(error, "eglInitialize(surfaceless) failed: EGL error 0x%x", eglGetError());
        return false;
      }
    }
    ++gDisplayUsers;
    display_ = display;
    return true;
  }

  EGLDisplay get() const { return display_; }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
};

class ContextHandle {
 public:
  ContextHandle() = default;
  ContextHandle(const ContextHandle&) = delete;
  ContextHandle& operator=(const ContextHandle&) = delete;
  ~ContextHandle() {
    if (context_ == EGL_NO_CONTEXT) return;
    if (eglGetCurrentContext() == context_) {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    eglDestroyContext(display_, context_);
  }

  void reset(EGLDisplay display, EGLContext context) {
    display_ = display;
    context_ = context;
  }
  EGLContext get() const { return context_; }
  bool makeCurrent() const {
    if (eglGetCurrentContext() == context_) return true;
    return eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE;
  }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

void deleteShader(GLuint name) { glDeleteShader(name); }
void deleteProgram(GLuint name) { glDeleteProgram(name); }
void deleteFramebuffer(GLuint name) { glDeleteFramebuffers(1, &name); }
void deleteRenderbuffer(GLuint name) { glDeleteRenderbuffers(1, &name); }
void deleteVertexArray(GLuint name) { glDeleteVertexArrays(1, &name); }

// Owns one GL object name; deleted while the owning context is current (Impl guarantees that).
template <void (*kDelete)(GLuint)>
class GlName {
 public:
  GlName() = default;
  GlName(const GlName&) = delete;
  GlName& operator=(const GlName&) = delete;
  ~GlName() {
    if (name_ != 0) kDelete(name_);
  }
  void reset(GLuint name) {
    if (name_ != 0) kDelete(name_);
    name_ = name;
  }
  GLuint get() const { return name_; }

 private:
  GLuint name_ = 0;
};

// A colour target and how glReadPixels delivers it.
struct Target {
  GlName<deleteRenderbuffer> renderbuffer;
  GlName<deleteFramebuffer> framebuffer;
  GLenum readFormat = GL_RGBA;
  GLenum readType = GL_UNSIGNED_BYTE;
  int readBytesPerPixel = 4;
};

// One linked program and where its uniforms live (-1 where the program does not use one).
struct Program {
  GlName<deleteProgram> program;
  GLint count = -1;
  GLint hinv = -1;
  GLint squares = -1;
  GLint outline = -1;
  GLint shade = -1;
  GLint focal = -1;
  GLint centre = -1;
  GLint albedo = -1;
  GLint bgTop = -1;
  GLint bgBottom = -1;
  GLint bgSlope = -1;
  GLint samples = -1;
  GLint gray = -1;
  GLint bgClutter = -1;
  GLint clutter = -1;
  GLint distK = -1;
  GLint distK3 = -1;
  GLint tag = -1;
  GLint cells = -1;
  // Corner sprites only.
  GLint pointOrigin = -1;
  GLint pointH = -1;
  GLint pointGrid = -1;
  GLint pointOutline = -1;
  GLint pointFocal = -1;
  GLint pointCentre = -1;
  GLint pointImage = -1;
  GLint pointDistK = -1;
  GLint pointDistK3 = -1;
};

}  // namespace

struct Renderer::Impl {
  // Declaration order is destruction order reversed: GL names go first while the context is
  // still alive and current (see ~Impl), then the context, then the display reference.
  DisplayRef display;
  ContextHandle context;
  Program backgroundProgram;
  Program sceneProgram;
  Program refineProgram;
  Program sceneTagProgram;  // SCENE and REFINE with TAGS: for scenes that hold a tag
  Program refineTagProgram;
  GlName<deleteVertexArray> vertexArray;
  Target gray;
  Target colour;

  CameraModel camera;
  std::unique_ptr<TagCodebook> codebook;
  double maxIdealR2 = 0;  // distortion only: the largest squared normalised radius of a pixel
  std::vector<uint8_t> scratch;  // width * height * 4, for readbacks that need converting
  std::array<char, 256> rendererName{};
  std::array<char, 256> lastError{};

  // Per-frame staging, sized once.
  static constexpr std::size_t kN = kMaxSceneTargets;
  std::array<float, kN * 9> hinv{};
  std::array<float, kN * 9> forward{};
  std::array<float, kN * 4> squares{};
  std::array<float, kN * 4> outline{};
  std::array<float, kN * 4> shade{};
  std::array<float, kN * 4> tag{};
  std::array<uint32_t, kN * 4> cells{};
  std::array<std::array<int, 4>, kN> scissor{};  // x, y, w, h; w = 0: nothing to draw
  std::array<bool, kN> refineTarget{};
  std::array<std::array<int, 2>, kN> refineGrid{};  // grid points across and down, minus one
  std::array<float, kN> refineOrigin{};
  bool anyTag = false;

  ~Impl() {
    if (context.get() != EGL_NO_CONTEXT) context.makeCurrent();
  }

  int fail(int code, const char* format, ...) __attribute__((format(printf, 3, 4)));
  bool setUp(const CameraModel& model, std::string* error);
  bool makeTarget(Target& target, GLenum internalFormat, GLenum preferredReadFormat,
                  int preferredBytes, std::string* error);
  bool link(Program& out, const char* vertexSource, const char* define, std::string* error);
  int stageScene(const Scene& scene);
  void imageBox(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, double x0, double y0, double x1,
                double y1, std::array<int, 4>& out) const;
  int stageBoard(uint32_t i, const SceneTarget& target, const Eigen::Matrix3d& r,
                 const Eigen::Vector3d& t);
  int stageTag(uint32_t i, const SceneTarget& target, const Eigen::Matrix3d& r,
               const Eigen::Vector3d& t);
  void upload(const Program& p, const Scene& scene, bool grayOut) const;
};

int Renderer::Impl::fail(int code, const char* format, ...) {
  va_list args;
  va_start(args, format);
  std::vsnprintf(lastError.data(), lastError.size(), format, args);
  va_end(args);
  return code;
}

namespace {

bool compile(GlName<deleteShader>& shader, GLenum type, const char* define, const char* extra,
             const char* source, std::string* error) {
  shader.reset(glCreateShader(type));
  if (shader.get() == 0) {
    setError(error, "glCreateShader failed: GL error 0x%x", glGetError());
    return false;
  }
  const char* parts[] = {"#version 300 es\n", define, extra, source};
  glShaderSource(shader.get(), 4, parts, nullptr);
  glCompileShader(shader.get());
  GLint ok = GL_FALSE;
  glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetShaderInfoLog(shader.get(), sizeof(log), nullptr, log);
    setError(error, "%s shader (%s) does not compile: %s",
             type == GL_VERTEX_SHADER ? "vertex" : "fragment", define, log);
    return false;
  }
  return true;
}

}  // namespace

bool Renderer::Impl::link(Program& out, const char* vertexSource, const char* define,
                          std::string* error) {
  GlName<deleteShader> vertex;
  GlName<deleteShader> fragment;
  // Cameras with distortion get the variant that models it; others do not pay for it.
  const char* distortion = camera.hasDistortion() ? "#define DISTORTION\n" : "";
  if (!compile(vertex, GL_VERTEX_SHADER, "", distortion, vertexSource, error)) return false;
  if (!compile(fragment, GL_FRAGMENT_SHADER, define, distortion, kFragmentShader, error))
    return false;
  out.program.reset(glCreateProgram());
  const GLuint p = out.program.get();
  glAttachShader(p, vertex.get());
  glAttachShader(p, fragment.get());
  glLinkProgram(p);
  // The shaders are freed with `vertex` and `fragment`; the linked program keeps its code.
  glDetachShader(p, vertex.get());
  glDetachShader(p, fragment.get());
  GLint linked = GL_FALSE;
  glGetProgramiv(p, GL_LINK_STATUS, &linked);
  if (linked != GL_TRUE) {
    char log[2048] = {};
    glGetProgramInfoLog(p, sizeof(log), nullptr, log);
    setError(error, "shader program (%s) does not link: %s", define, log);
    return false;
  }
  out.count = glGetUniformLocation(p, "uCount");
  out.hinv = glGetUniformLocation(p, "uHinv");
  out.squares = glGetUniformLocation(p, "uSquares");
  out.outline = glGetUniformLocation(p, "uOutline");
  out.shade = glGetUniformLocation(p, "uShade");
  out.focal = glGetUniformLocation(p, "uFocal");
  out.centre = glGetUniformLocation(p, "uCentre");
  out.albedo = glGetUniformLocation(p, "uAlbedo");
  out.bgTop = glGetUniformLocation(p, "uBgTop");
  out.bgBottom = glGetUniformLocation(p, "uBgBottom");
  out.bgSlope = glGetUniformLocation(p, "uBgSlope");
  out.samples = glGetUniformLocation(p, "uSamples");
  out.gray = glGetUniformLocation(p, "uGray");
  out.bgClutter = glGetUniformLocation(p, "uBgClutter");
  out.clutter = glGetUniformLocation(p, "uClutter");
  out.distK = glGetUniformLocation(p, "uDistK");
  out.distK3 = glGetUniformLocation(p, "uDistK3");
  out.tag = glGetUniformLocation(p, "uTag");
  out.cells = glGetUniformLocation(p, "uCells");
  out.pointOrigin = glGetUniformLocation(p, "uPointOrigin");
  out.pointDistK = glGetUniformLocation(p, "uPointDistK");
  out.pointDistK3 = glGetUniformLocation(p, "uPointDistK3");
  out.pointH = glGetUniformLocation(p, "uPointH");
  out.pointGrid = glGetUniformLocation(p, "uPointGrid");
  out.pointOutline = glGetUniformLocation(p, "uPointOutline");
  out.pointFocal = glGetUniformLocation(p, "uPointFocal");
  out.pointCentre = glGetUniformLocation(p, "uPointCentre");
  out.pointImage = glGetUniformLocation(p, "uPointImage");
  // Every program reads the background and the output kind; the scene programs the targets.
  if (out.bgTop < 0 || out.gray < 0) {
    setError(error, "shader program (%s) lacks its background uniforms", define);
    return false;
  }
  if (std::strcmp(define, "#define BACKGROUND\n") != 0 && (out.hinv < 0 || out.shade < 0)) {
    setError(error, "shader program (%s) lacks its target uniforms", define);
    return false;
  }
  if (std::strstr(define, "TAGS") != nullptr && (out.tag < 0 || out.cells < 0)) {
    setError(error, "shader program (%s) lacks its tag uniforms", define);
    return false;
  }
  return true;
}

bool Renderer::Impl::makeTarget(Target& target, GLenum internalFormat, GLenum preferredReadFormat,
                                int preferredBytes, std::string* error) {
  GLuint name = 0;
  glGenRenderbuffers(1, &name);
  target.renderbuffer.reset(name);
  glBindRenderbuffer(GL_RENDERBUFFER, name);
  glRenderbufferStorage(GL_RENDERBUFFER, internalFormat, camera.width, camera.height);
  name = 0;
  glGenFramebuffers(1, &name);
  target.framebuffer.reset(name);
  glBindFramebuffer(GL_FRAMEBUFFER, name);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            target.renderbuffer.get());
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    setError(error, "framebuffer of %dx%d (format 0x%x) is incomplete: 0x%x", camera.width,
             camera.height, internalFormat, status);
    return false;
  }
  // GLES always reads GL_RGBA/GL_UNSIGNED_BYTE; the implementation's extra format lets the
  // readback land directly in the caller's buffer when it matches the output.
  GLint format = 0;
  GLint type = 0;
  glGetIntegerv(GL_IMPLEMENTATION_COLOR_READ_FORMAT, &format);
  glGetIntegerv(GL_IMPLEMENTATION_COLOR_READ_TYPE, &type);
  if (static_cast<GLenum>(format) == preferredReadFormat &&
      static_cast<GLenum>(type) == GL_UNSIGNED_BYTE) {
    target.readFormat = preferredReadFormat;
    target.readBytesPerPixel = preferredBytes;
  } else {
    target.readFormat = GL_RGBA;
    target.readBytesPerPixel = 4;
  }
  target.readType = GL_UNSIGNED_BYTE;
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    setError(error, "setting up a %dx%d framebuffer failed: GL error 0x%x", camera.width,
             camera.height, e);
    return false;
  }
  return true;
}

bool Renderer::Impl::setUp(const CameraModel& model, std::string* error) {
  camera = model;
  if (camera.hasDistortion()) {
    if (const char* problem = distortionFoldsBack(camera, &maxIdealR2)) {
      setError(error, "%s", problem);
      return false;
    }
  }
  codebook = TagCodebook::create(error);
  if (codebook == nullptr) return false;
  if (!display.acquire(error)) return false;
  if (eglBindAPI(EGL_OPENGL_ES_API) != EGL_TRUE) {
    setError(error, "eglBindAPI(GLES) failed: EGL error 0x%x", eglGetError());
    return false;
  }
  // EGL_SURFACE_TYPE defaults to windows, which a surfaceless display has none of.
  const EGLint configAttributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE,
                                     EGL_PBUFFER_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configCount = 0;
  if (eglChooseConfig(display.get(), configAttributes, &config, 1, &configCount) != EGL_TRUE ||
      configCount < 1) {
    setError(error, "no EGL config supports OpenGL ES 3 (EGL error 0x%x)", eglGetError());
    return false;
  }
  const EGLint contextAttributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
  EGLContext raw = eglCreateContext(display.get(), config, EGL_NO_CONTEXT, contextAttributes);
  if (raw == EGL_NO_CONTEXT) {
    setError(error, "eglCreateContext(GLES 3) failed: EGL error 0x%x", eglGetError());
    return false;
  }
  context.reset(display.get(), raw);
  if (!context.makeCurrent()) {
    setError(error, "eglMakeCurrent without a surface failed: EGL error 0x%x", eglGetError());
    return false;
  }
  const auto* name = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  std::snprintf(rendererName.data(), rendererName.size(), "%s", name != nullptr ? name : "?");

  GLint maxSize = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxSize);
  if (camera.width > maxSize || camera.height > maxSize) {
    setError(error, "%dx%d exceeds the GL renderbuffer limit of %d", camera.width, camera.height,
             maxSize);
    return false;
  }
  if (!link(backgroundProgram, kFullScreenVertexShader, "#define BACKGROUND\n", error))
    return false;
  if (!link(sceneProgram, kFullScreenVertexShader, "#define SCENE\n", error)) return false;
  if (!link(refineProgram, kCornerVertexShader, "#define REFINE\n", error)) return false;
  if (!link(sceneTagProgram, kFullScreenVertexShader, "#define SCENE\n#define TAGS\n", error))
    return false;
  if (!link(refineTagProgram, kCornerVertexShader, "#define REFINE\n#define TAGS\n", error))
    return false;

  GLuint vao = 0;
  glGenVertexArrays(1, &vao);
  vertexArray.reset(vao);

  // Gray renders to one channel when the driver can read that channel back directly.
  if (!makeTarget(gray, GL_R8, GL_RED, 1, error)) return false;
  if (!makeTarget(colour, GL_RGBA8, GL_RGB, 3, error)) return false;

  glDisable(GL_DITHER);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  scratch.assign(static_cast<std::size_t>(camera.width) * camera.height * 4, 0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    setError(error, "GL setup failed: GL error 0x%x", e);
    return false;
  }
  return true;
}

void Renderer::Impl::imageBox(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, double x0,
                              double y0, double x1, double y1, std::array<int, 4>& out) const {
  // A target wholly in front of the camera projects inside the hull of its projected outline
  // (x0..x1, y0..y1 in its frame, metres), so only the pixels of that box need the scene
  // program. Otherwise every pixel might see it.
  const double kPadPx = camera.hasDistortion() ? 4.0 : 2.0;
  double umin = 1e30;
  double vmin = 1e30;
  double umax = -1e30;
  double vmax = -1e30;
  bool allInFront = true;
  // Distortion bends the outline's edges, so they are sampled along their length; a point that
  // no pixel sees (beyond the image's widest ray) may distort anywhere, so then every pixel is
  // shaded.
  const bool distorted = camera.hasDistortion();
  const int perEdge = distorted ? 32 : 1;
  const std::array<std::pair<double, double>, 5> loop{
      {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}}};
  for (int e = 0; e < 4 && allInFront; ++e) {
    for (int k = 0; k < perEdge; ++k) {
      const double f = static_cast<double>(k) / perEdge;
      const double x = loop[e].first + f * (loop[e + 1].first - loop[e].first);
      const double y = loop[e].second + f * (loop[e + 1].second - loop[e].second);
      const Eigen::Vector3d p = r.col(0) * x + r.col(1) * y + t;
      if (!(p.z() > 1e-6)) {
        allInFront = false;
        break;
      }
      Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
      if (distorted) {
        if (n.squaredNorm() > maxIdealR2 * 1.02) {
          allInFront = false;
          break;
        }
        n = distortNormalised(camera, n);
      }
      const double u = camera.fx * n.x() + camera.cx;
      const double v = camera.fy * n.y() + camera.cy;
      umin = std::min(umin, u);
      vmin = std::min(vmin, v);
      umax = std::max(umax, u);
      vmax = std::max(vmax, v);
    }
  }
  if (!allInFront) {
    out = {0, 0, camera.width, camera.height};
    return;
  }
  // Pixel u covers window x in [u, u+1): shade pixels floor(umin - pad) .. ceil(umax + pad).
  const double lo_u = std::clamp(std::floor(umin - kPadPx), 0.0, double(camera.width));
  const double lo_v = std::clamp(std::floor(vmin - kPadPx), 0.0, double(camera.height));
  const double hi_u = std::clamp(std::ceil(umax + kPadPx) + 1.0, 0.0, double(camera.width));
  const double hi_v = std::clamp(std::ceil(vmax + kPadPx) + 1.0, 0.0, double(camera.height));
  out = {static_cast<int>(lo_u), static_cast<int>(lo_v), static_cast<int>(hi_u - lo_u),
         static_cast<int>(hi_v - lo_v)};
}

int Renderer::Impl::stageBoard(uint32_t i, const SceneTarget& target, const Eigen::Matrix3d& r,
                               const Eigen::Vector3d& t) {
  if (const char* problem = checkerboardProblem(target.board)) {
    return fail(-EINVAL, "target %u: %s", target.id, problem);
  }
  const CheckerboardPattern& board = target.board;
  // Board point (x, y, 0) -> normalised image point is [r1 r2 t]. Scaled to squares it feeds
  // the corner sprites; its inverse feeds the per-pixel rays, and the inverse's third row
  // yields 1/z of the hit.
  Eigen::Matrix3d h;
  h.col(0) = r.col(0) * board.squareSizeM;
  h.col(1) = r.col(1) * board.squareSizeM;
  h.col(2) = t;
  const double det = h.determinant();
  const bool degenerate = !(std::abs(det) > 1e-15 * board.squareSizeM * board.squareSizeM);
  const Eigen::Matrix3d inverse =
      degenerate ? Eigen::Matrix3d::Zero().eval() : Eigen::Matrix3d(h.inverse());
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      hinv[i * 9 + col * 3 + row] = static_cast<float>(inverse(row, col));
      forward[i * 9 + col * 3 + row] = static_cast<float>(h(row, col));
    }
  }
  const double m = board.marginM / board.squareSizeM;
  squares[i * 4 + 0] = -1.0f;
  squares[i * 4 + 1] = -1.0f;
  squares[i * 4 + 2] = static_cast<float>(board.squaresX - 1);
  squares[i * 4 + 3] = static_cast<float>(board.squaresY - 1);
  outline[i * 4 + 0] = static_cast<float>(-1.0 - m);
  outline[i * 4 + 1] = static_cast<float>(-1.0 - m);
  outline[i * 4 + 2] = static_cast<float>(board.squaresX - 1 + m);
  outline[i * 4 + 3] = static_cast<float>(board.squaresY - 1 + m);
  std::fill_n(&tag[i * 4], 4, 0.0f);
  std::fill_n(&cells[i * 4], 4, 0u);
  refineGrid[i] = {board.squaresX, board.squaresY};
  refineOrigin[i] = -1.0f;
  if (degenerate) {
    // The camera centre lies in the board plane: the board is an invisible line.
    scissor[i] = {0, 0, 0, 0};
  } else {
    const double s = board.squareSizeM;
    imageBox(r, t, -s - board.marginM, -s - board.marginM, (board.squaresX - 1) * s + board.marginM,
             (board.squaresY - 1) * s + board.marginM, scissor[i]);
  }
  return degenerate ? 1 : 0;
}

int Renderer::Impl::stageTag(uint32_t i, const SceneTarget& target, const Eigen::Matrix3d& r,
                             const Eigen::Vector3d& t) {
  if (const char* problem = aprilTagProblem(target.tag)) {
    return fail(-EINVAL, "target %u: %s", target.id, problem);
  }
  const AprilTagPattern& p = target.tag;
  TagCells c;
  if (p.tagId >= 0) {
    if (codebook->cells(p.family, p.tagId, &c) != 0) {
      return fail(-EINVAL, "target %u: no tag %d in %s", target.id, p.tagId,
                  tagFamilyName(p.family));
    }
  } else {
    c.geometry = *tagFamilyGeometry(p.family);  // blank paper: no black cell
  }
  const int across = c.geometry.totalCells;
  const double cellM = p.sizeM / c.geometry.borderCells;
  const double half = 0.5 * across;
  // Cell coordinates u = x / cellM + across / 2 (the grid's first corner at 0): tag point
  // (x, y, 0) = ((u - half) cellM, (v - half) cellM, 0) -> camera is this homography.
  Eigen::Matrix3d h;
  h.col(0) = r.col(0) * cellM;
  h.col(1) = r.col(1) * cellM;
  h.col(2) = t - (r.col(0) + r.col(1)) * (half * cellM);
  const double det = h.determinant();
  const bool degenerate = !(std::abs(det) > 1e-15 * cellM * cellM);
  const Eigen::Matrix3d inverse =
      degenerate ? Eigen::Matrix3d::Zero().eval() : Eigen::Matrix3d(h.inverse());
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      hinv[i * 9 + col * 3 + row] = static_cast<float>(inverse(row, col));
      forward[i * 9 + col * 3 + row] = static_cast<float>(h(row, col));
    }
  }
  const double paper = 0.5 * p.paperM / cellM;
  std::fill_n(&squares[i * 4], 4, 0.0f);
  outline[i * 4 + 0] = static_cast<float>(half - paper);
  outline[i * 4 + 1] = static_cast<float>(half - paper);
  outline[i * 4 + 2] = static_cast<float>(half + paper);
  outline[i * 4 + 3] = static_cast<float>(half + paper);
  tag[i * 4 + 0] = static_cast<float>(across);
  tag[i * 4 + 1] = static_cast<float>(c.blackCount()) / static_cast<float>(across * across);
  tag[i * 4 + 2] = 0.0f;
  tag[i * 4 + 3] = 0.0f;
  for (int w = 0; w < 4; ++w) {
    const uint64_t word = c.black[static_cast<std::size_t>(w / 2)];
    cells[i * 4 + w] = static_cast<uint32_t>(w % 2 == 0 ? word : word >> 32);
  }
  // A blank sheet has no cell corners, only the paper's four.
  refineGrid[i] = p.tagId >= 0 ? std::array<int, 2>{across, across} : std::array<int, 2>{-1, -1};
  refineOrigin[i] = 0.0f;
  if (degenerate) {
    scissor[i] = {0, 0, 0, 0};
  } else {
    const double e = 0.5 * p.paperM;
    imageBox(r, t, -e, -e, e, e, scissor[i]);
  }
  return degenerate ? 1 : 0;
}

int Renderer::Impl::stageScene(const Scene& scene) {
  if (scene.count > kMaxSceneTargets) {
    return fail(-EINVAL, "scene has %u targets, at most %zu are supported", scene.count,
                kMaxSceneTargets);
  }
  const int samples = scene.settings.supersamples;
  if (samples < 1 || samples > kMaxSupersamples) {
    return fail(-EINVAL, "supersamples must be 1..%d, got %d", kMaxSupersamples, samples);
  }
  const Eigen::Vector3d lightRaw(scene.light.directionCam[0], scene.light.directionCam[1],
                                 scene.light.directionCam[2]);
  const double lightNorm = lightRaw.norm();
  if (!(lightNorm > 0) || !std::isfinite(lightNorm)) {
    return fail(-EINVAL, "light direction must be a finite non-zero vector");
  }
  const Eigen::Vector3d light = lightRaw / lightNorm;
  anyTag = false;
  uint32_t groupStart = 0;
  for (uint32_t i = 0; i < scene.count; ++i) {
    const SceneTarget& target = scene.targets[i];
    const Eigen::Matrix3d r = target.pose.orientation.normalized().toRotationMatrix();
    const Eigen::Vector3d& t = target.pose.positionM;
    if (!t.allFinite() || !r.allFinite()) {
      return fail(-EINVAL, "target %u: pose is not finite", target.id);
    }
    int staged = 0;
    if (target.kind == PatternKind::kCheckerboard) {
      staged = stageBoard(i, target, r, t);
    } else if (target.kind == PatternKind::kAprilTag) {
      staged = stageTag(i, target, r, t);
      anyTag = true;
    } else {
      return fail(-EINVAL, "target %u: unsupported pattern kind %d", target.id,
                  static_cast<int>(target.kind));
    }
    if (staged < 0) return staged;
    const bool degenerate = staged == 1;
    // A solid's faces are one group: they sit together, and the first one's index names it.
    const bool continues = i > 0 && target.solid != 0 && scene.targets[i - 1].solid == target.solid;
    if (!continues) {
      for (uint32_t j = 0; target.solid != 0 && j + 1 < i; ++j) {
        if (scene.targets[j].solid == target.solid) {
          return fail(-EINVAL, "target %u: the faces of solid %u are not next to each other",
                      target.id, target.solid);
        }
      }
      groupStart = i;
    }
    // The printed face looks along -z of the target: visible when the camera is on that side.
    const Eigen::Vector3d normalInto = r.col(2);
    const bool front = normalInto.dot(t) > 0;
    const double cosine = front ? normalInto.dot(light) : -normalInto.dot(light);
    const bool hidden = !front && target.solid != 0;
    shade[i * 4 + 0] =
        static_cast<float>(scene.light.ambient + scene.light.diffuse * std::max(0.0, cosine));
    shade[i * 4 + 1] = hidden ? -1.0f : front ? 1.0f : 0.0f;
    shade[i * 4 + 2] = static_cast<float>(groupStart);
    shade[i * 4 + 3] = 0.0f;
    if (hidden) scissor[i] = {0, 0, 0, 0};
    if (continues) {
      // Every box evaluates every target, so one box around all of a solid's visible faces
      // draws the solid once.
      std::array<int, 4>& g = scissor[groupStart];
      const std::array<int, 4> f = scissor[i];
      if (f[2] > 0 && f[3] > 0) {
        if (g[2] <= 0 || g[3] <= 0) {
          g = f;
        } else {
          const int x0 = std::min(g[0], f[0]);
          const int y0 = std::min(g[1], f[1]);
          const int x1 = std::max(g[0] + g[2], f[0] + f[2]);
          const int y1 = std::max(g[1] + g[3], f[1] + f[3]);
          g = {x0, y0, x1 - x0, y1 - y0};
        }
      }
      scissor[i] = {0, 0, 0, 0};
    }
    refineTarget[i] = front && !degenerate && samples > 1;
  }
  return 0;
}

void Renderer::Impl::upload(const Program& p, const Scene& s, bool grayOut) const {
  // glUniform* on location -1 is a no-op, so programs that lack a uniform just skip it.
  const GLsizei n = static_cast<GLsizei>(std::max<uint32_t>(s.count, 1));
  glUseProgram(p.program.get());
  glUniform1i(p.count, static_cast<GLint>(s.count));
  glUniformMatrix3fv(p.hinv, n, GL_FALSE, hinv.data());
  glUniform4fv(p.squares, n, squares.data());
  glUniform4fv(p.outline, n, outline.data());
  glUniform4fv(p.shade, n, shade.data());
  glUniform4fv(p.tag, n, tag.data());
  glUniform4uiv(p.cells, n, cells.data());
  glUniform2f(p.focal, static_cast<float>(camera.fx), static_cast<float>(camera.fy));
  glUniform2f(p.centre, static_cast<float>(camera.cx), static_cast<float>(camera.cy));
  glUniform3f(p.albedo, static_cast<float>(s.material.blackAlbedo),
              static_cast<float>(s.material.whiteAlbedo),
              static_cast<float>(s.material.backAlbedo));
  const Background& bg = s.background;
  const bool gradient = bg.kind != BackgroundKind::kFlat;
  const std::array<float, 3>& bottom = gradient ? bg.bottom : bg.top;
  glUniform3f(p.bgTop, bg.top[0], bg.top[1], bg.top[2]);
  glUniform3f(p.bgBottom, bottom[0], bottom[1], bottom[2]);
  glUniform1f(p.bgSlope,
              gradient && camera.height > 1 ? 1.0f / static_cast<float>(camera.height - 1) : 0.0f);
  glUniform1i(p.samples, s.settings.supersamples);
  glUniform1i(p.gray, grayOut ? 1 : 0);
  glUniform1i(p.bgClutter, bg.kind == BackgroundKind::kClutter ? 1 : 0);
  glUniform2f(p.clutter, static_cast<float>(bg.clutterSeed % (1u << 24)), bg.clutterCellPx);
  const auto& d = camera.distortion;
  glUniform4f(p.distK, static_cast<float>(d[0]), static_cast<float>(d[1]), static_cast<float>(d[2]),
              static_cast<float>(d[3]));
  glUniform1f(p.distK3, static_cast<float>(d[4]));
  glUniform4f(p.pointDistK, static_cast<float>(d[0]), static_cast<float>(d[1]),
              static_cast<float>(d[2]), static_cast<float>(d[3]));
  glUniform1f(p.pointDistK3, static_cast<float>(d[4]));
  glUniform2f(p.pointFocal, static_cast<float>(camera.fx), static_cast<float>(camera.fy));
  glUniform2f(p.pointCentre, static_cast<float>(camera.cx), static_cast<float>(camera.cy));
  glUniform2f(p.pointImage, static_cast<float>(camera.width), static_cast<float>(camera.height));
}

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

std::unique_ptr<Renderer> Renderer::create(const CameraModel& camera, std::string* error) {
  if (const std::string problem = camera.validate(); !problem.empty()) {
    setError(error, "invalid camera: %s", problem.c_str());
    return nullptr;
  }
  auto impl = std::make_unique<Impl>();
  if (!impl->setUp(camera, error)) return nullptr;
  return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

int Renderer::render(const Scene& scene, PixelFormat format, uint8_t* out, int strideBytes) {
  Impl& s = *impl_;
  s.lastError[0] = '\0';
  if (format != PixelFormat::kGray8 && format != PixelFormat::kRgb8) {
    return s.fail(-EINVAL, "render supports GREY and RGB3, not %s", pixelFormatName(format));
  }
  const int bpp = bytesPerPixel(format);
  const int width = s.camera.width;
  const int height = s.camera.height;
  if (out == nullptr) return s.fail(-EINVAL, "output buffer is null");
  if (strideBytes < width * bpp) {
    return s.fail(-EINVAL, "stride %d is less than %d pixels of %d bytes", strideBytes, width, bpp);
  }
  if (const int rc = s.stageScene(scene); rc != 0) return rc;
  if (!s.context.makeCurrent()) {
    return s.fail(-EIO, "eglMakeCurrent failed: EGL error 0x%x", eglGetError());
  }

  const bool gray = format == PixelFormat::kGray8;
  Target& target = gray ? s.gray : s.colour;
  glBindFramebuffer(GL_FRAMEBUFFER, target.framebuffer.get());
  glViewport(0, 0, width, height);
  glBindVertexArray(s.vertexArray.get());

  // Pass 1: the background everywhere (cheap).
  s.upload(s.backgroundProgram, scene, gray);
  glDisable(GL_SCISSOR_TEST);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  // Pass 2: the analytic scene over each target's box. Every box evaluates all targets, so
  // overlapping boxes write identical pixels and occlusion needs no ordering.
  if (scene.count > 0) {
    const Program& sceneProgram = s.anyTag ? s.sceneTagProgram : s.sceneProgram;
    const Program& refineProgram = s.anyTag ? s.refineTagProgram : s.refineProgram;
    s.upload(sceneProgram, scene, gray);
    glEnable(GL_SCISSOR_TEST);
    for (uint32_t i = 0; i < scene.count; ++i) {
      const std::array<int, 4>& box = s.scissor[i];
      if (box[2] <= 0 || box[3] <= 0) continue;
      glScissor(box[0], box[1], box[2], box[3]);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDisable(GL_SCISSOR_TEST);
    // Pass 3: supersample the few pixels around corners, overwriting pass 2 there.
    s.upload(refineProgram, scene, gray);
    for (uint32_t i = 0; i < scene.count; ++i) {
      if (!s.refineTarget[i]) continue;
      const std::array<int, 2>& grid = s.refineGrid[i];
      glUniformMatrix3fv(refineProgram.pointH, 1, GL_FALSE, &s.forward[i * 9]);
      glUniform2i(refineProgram.pointGrid, grid[0], grid[1]);
      glUniform1f(refineProgram.pointOrigin, s.refineOrigin[i]);
      glUniform4fv(refineProgram.pointOutline, 1, &s.outline[i * 4]);
      glDrawArrays(GL_POINTS, 0, (grid[0] + 1) * (grid[1] + 1) + 4);
    }
  }

  const bool direct = target.readBytesPerPixel == bpp && strideBytes % bpp == 0;
  if (direct) {
    // Row length in pixels makes GL skip the caller's padding instead of writing it.
    glPixelStorei(GL_PACK_ROW_LENGTH, strideBytes / bpp);
    glReadPixels(0, 0, width, height, target.readFormat, target.readType, out);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  } else {
    glReadPixels(0, 0, width, height, target.readFormat, target.readType, s.scratch.data());
  }
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    return s.fail(-EIO, "drawing or reading back the frame failed: GL error 0x%x", e);
  }
  if (!direct) {
    const int srcBpp = target.readBytesPerPixel;
    for (int v = 0; v < height; ++v) {
      const uint8_t* src = s.scratch.data() + static_cast<std::size_t>(v) * width * srcBpp;
      uint8_t* dst = out + static_cast<std::size_t>(v) * strideBytes;
      for (int u = 0; u < width; ++u) {
        for (int c = 0; c < bpp; ++c) dst[u * bpp + c] = src[u * srcBpp + c];
      }
    }
  }
  return 0;
}

const char* Renderer::lastError() const { return impl_->lastError.data(); }
const CameraModel& Renderer::camera() const { return impl_->camera; }
const char* Renderer::glRendererName() const { return impl_->rendererName.data(); }

const char* aprilTagProblem(const AprilTagPattern& tag) {
  const TagFamilyGeometry* g = tagFamilyGeometry(tag.family);
  if (g == nullptr) return "unknown tag family";
  if (tag.tagId < -1 || tag.tagId >= tagFamilyIdCount(tag.family)) {
    return "tagId is not an id of its family (nor -1 for blank paper)";
  }
  if (!std::isfinite(tag.sizeM) || tag.sizeM <= 0) return "tag sizeM must be a finite number > 0";
  if (!std::isfinite(tag.paperM)) return "tag paperM must be finite";
  if (tag.tagId == -1) return nullptr;  // blank paper has no ink
  // A little slack so that paper exactly the size of the ink passes despite rounding.
  const double ink = tag.sizeM * g->inkCells() / g->borderCells;
  if (tag.paperM < ink * (1 - 1e-9)) {
    return "tag paperM must cover the tag's ink (sizeM, or 9/5 sizeM for tagStandard41h12)";
  }
  return nullptr;
}

const char* checkerboardProblem(const CheckerboardPattern& board) {
  if (board.squaresX < 2 || board.squaresX > 1000) return "squaresX must be 2..1000";
  if (board.squaresY < 2 || board.squaresY > 1000) return "squaresY must be 2..1000";
  if (!std::isfinite(board.squareSizeM) || board.squareSizeM <= 0) {
    return "squareSizeM must be a finite number > 0";
  }
  if (!std::isfinite(board.marginM) || board.marginM < 0) {
    return "marginM must be a finite number >= 0";
  }
  return nullptr;
}

Eigen::Vector3d checkerboardCentreM(const CheckerboardPattern& board) {
  // Squares span [-s, (n-1)s] on each axis and the margin is symmetric.
  return Eigen::Vector3d(0.5 * (board.squaresX - 2) * board.squareSizeM,
                         0.5 * (board.squaresY - 2) * board.squareSizeM, 0.0);
}

Background Background::flat(float r, float g, float b) {
  Background bg;
  bg.kind = BackgroundKind::kFlat;
  bg.top = {r, g, b};
  bg.bottom = bg.top;
  return bg;
}

Background Background::clutter(uint32_t seed, float cellPx) {
  Background bg;
  bg.kind = BackgroundKind::kClutter;
  bg.top = {0.1f, 0.1f, 0.1f};
  bg.bottom = {0.85f, 0.85f, 0.85f};
  bg.clutterSeed = seed;
  bg.clutterCellPx = cellPx;
  return bg;
}

Background Background::sky() {
  Background bg;
  bg.kind = BackgroundKind::kSkyGradient;
  bg.top = {0.45f, 0.62f, 0.88f};
  bg.bottom = {0.86f, 0.88f, 0.90f};
  return bg;
}

}  // namespace edgetrack
