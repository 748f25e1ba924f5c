uniform mat3 uPointH;        // board (squares) -> normalised image point, homogeneous
uniform ivec2 uPointGrid;    // squaresX, squaresY (a tag: its cells across, twice)
uniform float uPointOrigin;  // the first grid point's coordinate: -1 for boards, 0 for tags
uniform vec4 uPointOutline;  // outline in squares
uniform vec2 uPointFocal;
uniform vec2 uPointCentre;
uniform vec2 uPointImage;    // width, height
#if defined(DISTORTION)
uniform vec4 uPointDistK;    // k1 k2 p1 p2
uniform float uPointDistK3;
#endif
void main() {
  int cols = uPointGrid.x + 1;
  int gridPoints = cols * (uPointGrid.y + 1);
  vec2 b;
  if (gl_VertexID < gridPoints) {
    b = vec2(float(gl_VertexID % cols), float(gl_VertexID / cols)) + uPointOrigin;
  } else {
    int c = gl_VertexID - gridPoints;
    b = vec2(c % 2 == 0 ? uPointOutline.x : uPointOutline.z,
             c < 2 ? uPointOutline.y : uPointOutline.w);
  }
  vec3 p = uPointH * vec3(b, 1.0);
  gl_PointSize = 5.0;
  if (p.z <= 1e-9) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // behind the camera: clipped
    return;
  }
  vec2 n = p.xy / p.z;
#if defined(DISTORTION)
  float r2 = dot(n, n);
  float radial = 1.0 + r2 * (uPointDistK.x + r2 * (uPointDistK.y + r2 * uPointDistK3));
  n = vec2(n.x * radial + 2.0 * uPointDistK.z * n.x * n.y + uPointDistK.w * (r2 + 2.0 * n.x * n.x),
           n.y * radial + uPointDistK.z * (r2 + 2.0 * n.y * n.y) + 2.0 * uPointDistK.w * n.x * n.y);
#endif
  vec2 pixel = n * uPointFocal + uPointCentre;
  gl_Position = vec4((pixel + 0.5) / uPointImage * 2.0 - 1.0, 0.0, 1.0);
}
