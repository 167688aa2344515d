// Writes the averaged splat colours and their depths into the frame; the depth test
// against the raster depth keeps whichever is nearer.
//
// Hole filling: splats sit at their voxel's sample centroid, which may be anywhere in
// the voxel, so neighbouring centroids can be up to 1.7 voxel sides apart on screen
// and leave pinholes and one-pixel cracks that show the background. fv-bench
// measured this on the isosurface: at 2 px those holes cost more than the splat
// size could buy back (bigger splats grow the silhouettes instead). A pixel no splat
// reached takes the nearest surface of its 8 neighbours when at least 5 of them are
// covered and they lie on both sides of it along two directions: a hole or a crack,
// never the pixel just outside a straight silhouette (3 covered, on one side).
// Where a surface behind showed through such a pinhole in the same batch, the pixel
// is covered but farther than all 8 neighbours (a speck): it is filled the same way.
// Specks are worse than holes: a dot of another surface's colour, and a depth that
// lets the box queries of nodes behind pass (fv-bench, 2-8 px: 1-20% fewer
// primitives filled, and a slightly better picture).
layout(std430, binding = 0) buffer Depth { uint depthBits[]; };
layout(std430, binding = 1) buffer Accum { uvec2 accum[]; };  // R | G << 16, B | count << 16
uniform ivec2 uSize;
uniform float uNear;
uniform int uFillHoles;
out vec4 oColor;

vec3 average(uvec2 a) { return vec3(a.x & 0xFFFFu, a.x >> 16, a.y & 0xFFFFu) / (255.0 * float(a.y >> 16)); }

// Neighbours 0..7 row by row; k and 7 - k are opposite.
const ivec2 kOffs[8] = ivec2[8](ivec2(-1, -1), ivec2(0, -1), ivec2(1, -1), ivec2(-1, 0), ivec2(1, 0), ivec2(-1, 1),
                                ivec2(0, 1), ivec2(1, 1));
const int kOrder[8] = int[8](1, 3, 4, 6, 0, 2, 5, 7);  // edges, then corners

float depthAt(ivec2 p) { return uintBitsToFloat(depthBits[uint(p.y * uSize.x + p.x)]); }

// The pixel takes the nearest surface among its covered neighbours: those within 2%
// of the nearest depth, averaged.
void fill(ivec2 p, float z[8], uint covered, float zmin) {
  vec3 sum = vec3(0.0);
  float w = 0.0;
  for (int k = 0; k < 8; ++k)
    if ((covered >> k & 1u) != 0u && z[k] <= zmin * 1.02) {
      ivec2 q = p + kOffs[k];
      sum += average(accum[uint(q.y * uSize.x + q.x)]);
      w += 1.0;
    }
  oColor = vec4(sum / w, 1.0);
  gl_FragDepth = uNear / zmin;
}

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  const float inf = uintBitsToFloat(0x7F800000u);
  const bool interior = p.x > 0 && p.y > 0 && p.x < uSize.x - 1 && p.y < uSize.y - 1;
  float depth = depthAt(p);
  float z[8];
  float zmin = inf;
  if (depth < inf) {  // a splat's pixels all get a depth and a weight
    // A speck: farther than all 8 neighbours by over 2%. Most pixels stop at their
    // first neighbour.
    bool speck = uFillHoles != 0 && interior;
    for (int e = 0; e < 8 && speck; ++e) {
      int k = kOrder[e];
      z[k] = depthAt(p + kOffs[k]);
      speck = z[k] * 1.02 < depth;
      zmin = min(zmin, z[k]);
    }
    if (speck) {
      fill(p, z, 0xFFu, zmin);
      return;
    }
    oColor = vec4(average(accum[uint(p.y * uSize.x + p.x)]), 1.0);
    gl_FragDepth = uNear / depth;
    return;
  }
  // A hole. Depths only: the background, most of the frame, is rejected after the
  // four edge neighbours (5 covered of 8 need one of them), and colours are read for
  // a fill only.
  if (uFillHoles == 0 || !interior) discard;
  uint covered = 0u;
  for (int e = 0; e < 8; ++e) {
    if (e == 4 && covered == 0u) discard;
    int k = kOrder[e];
    z[k] = depthAt(p + kOffs[k]);
    if (z[k] < inf) {
      covered |= 1u << k;
      zmin = min(zmin, z[k]);
    }
  }
  int pairs = 0;
  for (int k = 0; k < 4; ++k) pairs += int((covered >> k & 1u) != 0u && (covered >> (7 - k) & 1u) != 0u);
  if (bitCount(covered) < 5 || pairs < 2) discard;
  fill(p, z, covered, zmin);
}
