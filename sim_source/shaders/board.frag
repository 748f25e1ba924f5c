precision highp float;
precision highp int;

const int kMaxTargets = 32;  // kMaxSceneTargets

uniform int uCount;
uniform mat3 uHinv[kMaxTargets];     // normalised image point (x, y, 1) -> pattern units, w = 1/z
uniform vec4 uSquares[kMaxTargets];  // checker area in squares: xmin, ymin, xmax, ymax
uniform vec4 uOutline[kMaxTargets];  // printed area (squares + margin, or paper) in units
// x: light factor; y: 1 printed face seen, 0 back seen, -1 hidden (a solid's back face);
// z: the index of the first target of its solid (its own index for a free-standing sheet)
uniform vec4 uShade[kMaxTargets];
#if defined(TAGS)
uniform vec4 uTag[kMaxTargets];      // x: cells across (0: a board), y: mean black of the cells
uniform uvec4 uCells[kMaxTargets];   // bit row * cells + col: that cell is black
#endif
uniform vec2 uFocal;
uniform vec2 uCentre;
uniform vec3 uAlbedo;                // black, white, back
uniform vec3 uBgTop;
uniform vec3 uBgBottom;
uniform float uBgSlope;              // gradient per image row; 0 for a flat background
uniform int uSamples;
uniform int uGray;
uniform int uBgClutter;              // 1: clutter between uBgTop and uBgBottom
uniform vec2 uClutter;               // seed, largest cell size in pixels
#if defined(DISTORTION)
uniform vec4 uDistK;                 // k1 k2 p1 p2
uniform float uDistK3;
#endif

out vec4 fragColor;

// A footprint's spread across one board axis, with the reciprocals coverage() needs. The pixel
// mapped through the local Jacobian is a parallelogram whose extent along an axis is the sum of
// two uniforms of widths a >= b: a trapezoid.
struct Spread {
  float h1;      // (a + b) / 2: no coverage beyond
  float h2;      // (a - b) / 2: linear within
  float invA;    // 1 / a
  float inv2ab;  // 1 / (2 a b)
};

Spread spread(float w0, float w1) {
  float a = max(w0, w1) + 1e-9;
  float b = min(w0, w1);
  return Spread(0.5 * (a + b), 0.5 * (a - b), 1.0 / a, 0.5 / (a * b + 1e-30));
}

// Fraction of the footprint centred d past an edge that lies past it: the trapezoid's CDF, the
// exact box-filtered coverage of a straight edge. Branch-free; nothing cancels when b is tiny.
float coverage(float d, Spread s) {
  float ad = abs(d);
  float e = max(s.h1 - ad, 0.0);
  float t = ad <= s.h2 ? ad * s.invA : 0.5 - e * e * s.inv2ab;
  return 0.5 + sign(d) * t;
}

// Coverage of the interval [lo, hi] on one axis.
float span(float p, float lo, float hi, Spread s) {
  return coverage(p - lo, s) - coverage(p - hi, s);
}

// Mean over the footprint of the square wave that is +1 where floor(p) is even and -1 elsewhere,
// clipped to zero outside [lo, hi] (the squares' extent on this axis). Exact while the footprint
// reaches no edge but the nearest one (narrower than a square); wider footprints (far or edge-on
// boards) fade to zero, the pattern's mean, instead of aliasing.
float clippedSquareWave(float p, float lo, float hi, Spread s) {
  float k = floor(p + 0.5);
  float wave = k - 2.0 * floor(0.5 * k) == 0.0 ? 1.0 : -1.0;  // the wave on [k, k+1)
  float right = k >= lo && k + 1.0 <= hi ? wave : 0.0;
  float left = k - 1.0 >= lo && k <= hi ? -wave : 0.0;
  float value = mix(left, right, coverage(p - k, s));
  return value * clamp(2.0 - 4.0 * s.h1, 0.0, 1.0);
}

#if defined(TAGS)
float cellBlack(uvec4 cells, int across, int col, int row) {
  bool inside = col >= 0 && row >= 0 && col < across && row < across;
  int n = clamp(row * across + col, 0, 127);
  uint word = cells[n >> 5];
  return inside ? float((word >> uint(n & 31)) & 1u) : 0.0;
}

// Mean blackness of the tag's cells over the footprint at p: the separable filter of each of the
// 3 x 3 cells around p, exact for straight cell edges while the footprint reaches no further than
// one cell either side; the weight that falls beyond goes to the cells' mean.
float tagBlack(vec2 p, Spread sx, Spread sy, vec4 tag, uvec4 cells) {
  vec2 k = floor(p);
  vec2 f = p - k;
  vec4 ex = vec4(coverage(f.x + 1.0, sx), coverage(f.x, sx), coverage(f.x - 1.0, sx),
                 coverage(f.x - 2.0, sx));
  vec4 ey = vec4(coverage(f.y + 1.0, sy), coverage(f.y, sy), coverage(f.y - 1.0, sy),
                 coverage(f.y - 2.0, sy));
  vec3 wx = ex.xyz - ex.yzw;  // cells k-1, k, k+1
  vec3 wy = ey.xyz - ey.yzw;
  int across = int(tag.x);
  ivec2 c = ivec2(k) - 1;
  float sum = 0.0;
  for (int r = 0; r < 3; ++r) {
    float row = cellBlack(cells, across, c.x, c.y + r) * wx.x +
                cellBlack(cells, across, c.x + 1, c.y + r) * wx.y +
                cellBlack(cells, across, c.x + 2, c.y + r) * wx.z;
    sum += row * wy[r];
  }
  return sum + (1.0 - (ex.x - ex.w) * (ey.x - ey.w)) * tag.y;
}
#endif

uint hash(uvec3 v) {
  uint h = v.x * 0x8da6b343u ^ v.y * 0xd8163841u ^ v.z * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}

float unit(uint h) { return float(h >> 8) * (1.0 / 16777216.0); }

// Three layers of cells; in each cell a rectangle covering a random part of it, drawn with
// probability 0.6 in a random grey. The finest layer drawn wins.
vec3 clutterAt(vec2 pixel) {
  float grey = unit(hash(uvec3(uint(uClutter.x), 7u, 11u)));
  float cell = uClutter.y;
  for (int layer = 0; layer < 3; ++layer) {
    vec2 offset = vec2(unit(hash(uvec3(uint(uClutter.x), uint(layer), 1u))),
                       unit(hash(uvec3(uint(uClutter.x), uint(layer), 2u)))) * cell;
    vec2 c = floor((pixel + offset) / cell);
    vec2 f = (pixel + offset) / cell - c;
    uvec3 key = uvec3(uvec2(ivec2(c) + 4096), uint(uClutter.x) * 3u + uint(layer));
    uint h1 = hash(key);
    uint h2 = hash(key + uvec3(0u, 0u, 0x9e3779b9u));
    vec2 lo = vec2(unit(h1), unit(h1 * 747796405u)) * 0.45;
    vec2 hi = 1.0 - vec2(unit(h2), unit(h2 * 747796405u)) * 0.45;
    bool inside = unit(h1 ^ h2) < 0.6 && f.x >= lo.x && f.y >= lo.y && f.x <= hi.x && f.y <= hi.y;
    grey = inside ? unit(h2 ^ 0x5bd1e995u) : grey;
    cell *= 0.45;
  }
  return mix(uBgTop, uBgBottom, grey);
}

vec3 backgroundAt(vec2 pixel) {
  if (uBgClutter != 0) return clutterAt(pixel);
  return mix(uBgTop, uBgBottom, clamp(pixel.y * uBgSlope, 0.0, 1.0));
}

#if defined(DISTORTION)
// OpenCV's forward model on a normalised point, and its Jacobian d(distorted) / d(ideal).
vec2 distortPoint(vec2 p, out mat2 jac) {
  float k1 = uDistK.x;
  float k2 = uDistK.y;
  float p1 = uDistK.z;
  float p2 = uDistK.w;
  float r2 = dot(p, p);
  float radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * uDistK3));
  float dRadial = k1 + r2 * (2.0 * k2 + 3.0 * uDistK3 * r2);  // d radial / d r2
  vec2 d = vec2(p.x * radial + 2.0 * p1 * p.x * p.y + p2 * (r2 + 2.0 * p.x * p.x),
                p.y * radial + p1 * (r2 + 2.0 * p.y * p.y) + 2.0 * p2 * p.x * p.y);
  float cross = 2.0 * p.x * p.y * dRadial + 2.0 * p1 * p.x + 2.0 * p2 * p.y;
  jac = mat2(radial + 2.0 * p.x * p.x * dRadial + 2.0 * p1 * p.y + 6.0 * p2 * p.x, cross,
             cross, radial + 2.0 * p.y * p.y * dRadial + 6.0 * p1 * p.y + 2.0 * p2 * p.x);
  return d;
}

// The ideal normalised point whose distortion is `target`, by Newton's method from the target
// itself; jacInv maps a step of the distorted point to a step of the ideal one.
vec2 undistortPoint(vec2 target, out mat2 jacInv) {
  vec2 p = target;
  mat2 jac;
  for (int k = 0; k < 8; ++k) {
    vec2 d = distortPoint(p, jac);
    p -= inverse(jac) * (d - target);
  }
  distortPoint(p, jac);
  jacInv = inverse(jac);
  return p;
}
#endif

// Files a layer of 1/z `w`, coverage `a` and coverage-weighted radiance `ar` among the two
// nearest so far (w0 nearer than w1).
void keepNearest(float w, float a, float ar, inout float w0, inout float a0, inout float r0,
                 inout float w1, inout float a1, inout float r1) {
  if (!(a > 0.0)) return;
  float alpha = min(a, 1.0);
  float radiance = ar / a;
  if (w > w0) {
    w1 = w0; a1 = a0; r1 = r0;
    w0 = w; a0 = alpha; r0 = radiance;
  } else if (w > w1) {
    w1 = w; a1 = alpha; r1 = radiance;
  }
}

// Radiance of what the ray through `pixel` sees, box-filtered over a square footprint of `size`
// pixels.
vec3 shade(vec2 pixel, float size) {
  // The normalised ray and the footprint's two sides in normalised coordinates.
#if defined(DISTORTION)
  mat2 jacInv;
  vec2 n = undistortPoint((pixel - uCentre) / uFocal, jacInv);
  vec2 stepU = jacInv * vec2(size / uFocal.x, 0.0);
  vec2 stepV = jacInv * vec2(0.0, size / uFocal.y);
#else
  vec2 n = (pixel - uCentre) / uFocal;
  vec2 step = vec2(size) / uFocal;
#endif
  float w0 = 0.0;
  float w1 = 0.0;
  float a0 = 0.0;
  float a1 = 0.0;
  float r0 = 0.0;
  float r1 = 0.0;
  // The solid (or sheet) being summed: its coverage, coverage-weighted radiance, nearest 1/z.
  float group = uShade[0].z;
  float ga = 0.0;
  float gr = 0.0;
  float gw = 0.0;
  int i = 0;
  do {
    mat3 h = uHinv[i];
    vec3 q = h * vec3(n, 1.0);
    vec2 b = q.xy / q.z;
    // Analytic Jacobian of the board coordinates: the footprint's steps along u and v.
#if defined(DISTORTION)
    vec2 gx = (h[0].xy - b * h[0].z) / q.z;
    vec2 gy = (h[1].xy - b * h[1].z) / q.z;
    vec2 du = gx * stepU.x + gy * stepU.y;
    vec2 dv = gx * stepV.x + gy * stepV.y;
#else
    vec2 du = (h[0].xy - b * h[0].z) * (step.x / q.z);
    vec2 dv = (h[1].xy - b * h[1].z) * (step.y / q.z);
#endif
    Spread sx = spread(abs(du.x), abs(dv.x));
    Spread sy = spread(abs(du.y), abs(dv.y));
    vec4 o = uOutline[i];
    // q.z <= 0: the ray meets this plane behind the camera, or never.
    float alpha = q.z > 0.0 ? span(b.x, o.x, o.z, sx) * span(b.y, o.y, o.w, sy) : 0.0;
    // Black where inside the squares and floor(x) + floor(y) is even: with I the squares'
    // indicator and w the square wave per axis, black = (Ix Iy + (Ix wx)(Iy wy)) / 2, whose four
    // factors are each filtered exactly in one dimension.
    vec4 s = uSquares[i];
    float black = 0.5 * (span(b.x, s.x, s.z, sx) * span(b.y, s.y, s.w, sy) +
                         clippedSquareWave(b.x, s.x, s.z, sx) * clippedSquareWave(b.y, s.y, s.w, sy));
#if defined(TAGS)
    vec4 tag = uTag[i];
    black = tag.x > 0.0 ? tagBlack(b, sx, sy, tag, uCells[i]) : black;
#endif
    vec4 sh = uShade[i];
    float albedo = sh.y > 0.5 ? mix(uAlbedo.y, uAlbedo.x, black) : uAlbedo.z;
    float radiance = albedo * sh.x;
    alpha = sh.y < -0.5 ? 0.0 : alpha;
    // Keep the two nearest layers (largest 1/z) so a nearer target's anti-aliased outline blends
    // over the target behind it rather than over the background. The faces of one convex solid
    // tile its outline without overlapping, so their coverages add into one layer.
    if (sh.z != group) {
      keepNearest(gw, ga, gr, w0, a0, r0, w1, a1, r1);
      group = sh.z;
      ga = 0.0;
      gr = 0.0;
      gw = 0.0;
    }
    if (alpha > 0.0 && i < uCount) {  // the loop runs once even for an empty scene
      ga += alpha;
      gr += alpha * radiance;
      gw = max(gw, q.z);
    }
    ++i;
  } while (i < uCount);
  keepNearest(gw, ga, gr, w0, a0, r0, w1, a1, r1);
  return mix(mix(backgroundAt(pixel), vec3(r1), a1), vec3(r0), a0);
}

void main() {
  // GL window coordinates put pixel centres at +0.5, OpenCV at integers. GL row y is image row
  // v, so glReadPixels' first row is image row 0.
  vec2 pixel = gl_FragCoord.xy - 0.5;
#if defined(BACKGROUND)
  vec3 rgb = backgroundAt(pixel);
#elif defined(SCENE)
  // One analytic evaluation over the whole pixel is exact for flat areas and straight edges.
  vec3 rgb = shade(pixel, 1.0);
#else
  float size = 1.0 / float(uSamples);
  vec3 rgb = vec3(0.0);
  int k = 0;
  do {
    vec2 offset = (vec2(float(k % uSamples), float(k / uSamples)) + 0.5) * size - 0.5;
    rgb += shade(pixel + offset, size);
    ++k;
  } while (k < uSamples * uSamples);
  rgb *= size * size;
#endif
  if (uGray != 0) rgb = vec3(dot(rgb, vec3(0.299, 0.587, 0.114)));
  fragColor = vec4(rgb, 1.0);
}
