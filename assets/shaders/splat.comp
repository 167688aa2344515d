// Compute-shader splatting (after Schütz et al. 2021), with 32-bit atomics only:
// pass 0 keeps the nearest linear depth per pixel (atomicMin on float bits, which
// order like the floats for positive values); pass 1 adds the colour of every splat
// within a depth epsilon of that nearest one, so overlapping splats of one surface
// average (which also antialiases). Colour sums are packed two channels to a word: 2
// atomics per pixel, not 4 (weighting by the distance to each splat's centre, with 4,
// gained 0.1 dB for 12% more time on large splats). splat_resolve.frag then writes the averages and
// depths into the frame, depth-tested against what the raster pipeline drew (and
// earlier resolves): splats behind it lose there, so the passes need not read the
// raster depth (binding it doubled the depth pass on llvmpipe).
//
// The pass (SPLAT_PASS 0 or 1) and the class (SPLAT_K2 0: K1a and K1b, 1: K2) are
// compile-time constants, one program each, never uniforms: llvmpipe runs both sides
// of every branch under a lane mask, uniform or not, so a branch on the pass or the
// class cost as much as taking it. Split so, the depth pass went from 102 to 58-65
// ns a voxel and the colour pass from 110 to 68-76 (isosurface 10M, --leaf-tris
// 2048, at framing).
//
// One dispatch covers every queued node of one class on one GPU-cache page. Each node's voxels
// start on a workgroup boundary, so a workgroup reads its node index once from a
// table (a per-invocation binary search cost a third of the frame on llvmpipe), and
// each invocation its node's descriptor once for all of its voxels.
layout(local_size_x = 64) in;

layout(std430, binding = 0) buffer Depth { uint depthBits[]; };
layout(std430, binding = 1) buffer Accum { uvec2 accum[]; };  // R | G << 16, B | count << 16

struct Node {
  uint first, count, pos, normal;  // first voxel (a multiple of a workgroup's voxels); byte offsets into the page
  uint color, back, slot, transform;  // slot: the node's visibility flag
  vec4 boxLo;   // w: voxel side, local units
  vec4 boxExt;  // w: voxel side in eye units (the depth epsilon)
  // clip(q) = clip0 + q.x clipX + q.y clipY + q.z clipZ for q in [0,1]^3 (box corner
  // and edges through the MVP, done once per node on the CPU); the same for eye depth.
  vec4 clip0, clipX, clipY, clipZ;
  vec4 depth;   // eye depth = depth.w + dot(depth.xyz, q)
};
struct Transform {
  mat4 mvp;
  mat4 modelView;
  vec4 eyeLocal;  // w: pixel scale (focal length in pixels times instance scale)
  vec4 sunLocal;
};
layout(std430, binding = 3) readonly buffer Nodes { Node nodes[]; };
layout(std430, binding = 4) readonly buffer Transforms { Transform transforms[]; };
layout(std430, binding = 5) readonly buffer Groups { uint groupNode[]; };  // node of each workgroup
// Per node drawn this frame: 1 once any of its splats is front-most in its batch
// (the renderer's occlusion-query result for the node).
layout(std430, binding = 6) writeonly buffer Visible { uint visibleFlags[]; };

uniform float uSplatScale;
uniform ivec2 uSize;
uniform uint uGroupBase;  // first workgroup of this dispatch (dispatches are capped in size)
// Voxels each invocation splats, one after the other (SplatRasterizer.h: 8 on
// llvmpipe, where an invocation's fixed cost rivals a splat's).
uniform uint uVoxelsPerInvocation;
uniform vec3 uClassTintK2;  // uClassTint (common.glsl) is K1's here

// Voxel i of node nd: pass 0 its depth, pass 1 its colour.
void splat(uint i, Node nd, Transform tf) {

  uint pb = nd.pos + i * 6u;
  vec3 q = readUnorm16x3(pb);
  vec4 clip = nd.clip0 + q.x * nd.clipX + q.y * nd.clipY + q.z * nd.clipZ;
  if (clip.w <= 0.0) return;
  float z = nd.depth.w + dot(nd.depth.xyz, q);
  if (z <= 0.0) return;
  vec2 pix = (clip.xy / clip.w * 0.5 + 0.5) * vec2(uSize);
  float radius = 0.5 * clamp(nd.boxLo.w * tf.eyeLocal.w / z * uSplatScale, 1.0, 64.0);
  float r2 = max(radius * radius, 0.5);

  // The splat is the voxel's surface patch seen from the eye: a disc in the plane
  // of its normal, so an ellipse on screen, squeezed along the projected normal by
  // |n . v| (surface splatting). Screen-aligned discs of edge-on voxels covered as
  // much as facing ones: they stuck out of folds and silhouettes as dark specks.
  vec3 p = nd.boxLo.xyz + q * nd.boxExt.xyz;
  // Small splats too: drawn as circles below 1.5 px across, the isosurface at 1 px
  // lost 2.4 dB (fv-bench, 2.5x the framing distance) for 20% less frame time.
  float squeeze = 1.0;
  vec2 axis = vec2(1.0, 0.0);
  {
    vec3 v = normalize(tf.eyeLocal.xyz - p);
    vec3 sn;
    if (SPLAT_K2 != 0) {
      vec3 av = abs(v);
      int face = av.x >= av.y && av.x >= av.z ? (v.x <= 0.0 ? 0 : 1) : av.y >= av.z ? (v.y <= 0.0 ? 2 : 3) : (v.z <= 0.0 ? 4 : 5);
      sn = octDecode(readSnorm2(nd.normal + (i * 6u + uint(face)) * 4u));
    } else {
      sn = octDecode(readSnorm2(nd.normal + i * 4u));
    }
    // Never thinner than 0.15 of the disc: the voxel's normal is a fit, and curved
    // patches seen edge-on still cover a sliver (fv-bench best of 0.08-1.0).
    vec3 ne = mat3(tf.modelView) * sn, ve = mat3(tf.modelView) * v;
    vec2 major = (ne - dot(ne, ve) * ve).xy;  // the projected normal: the squeezed axis
    float ml = length(major);
    if (ml > 1e-6) {
      squeeze = max(0.15, abs(dot(sn, v)));
      axis = major / ml;
    }
  }
  float invSq = 1.0 / (squeeze * squeeze);
  // The ellipse's bounding box: semi-axes radius * squeeze along `axis` and radius
  // across it.
  vec2 extent = radius * sqrt(squeeze * squeeze * axis * axis + axis.yx * axis.yx);
  ivec2 a = ivec2(floor(pix - extent + 0.5)), b = ivec2(floor(pix + extent - 0.5));
  if (radius <= 0.5) a = b = ivec2(floor(pix));
  bvec2 thin = greaterThan(a, b);  // under a pixel across: the centre's pixel
  a = mix(a, ivec2(floor(pix)), thin);
  b = mix(b, ivec2(floor(pix)), thin);
  a = max(a, ivec2(0));
  b = min(b, uSize - 1);
  if (any(greaterThan(a, b))) return;

  if (SPLAT_PASS == 0) {
    uint zb = floatBitsToUint(z);
    for (int y = a.y; y <= b.y; ++y)
      for (int x = a.x; x <= b.x; ++x) {
        vec2 dd = vec2(x, y) + 0.5 - pix;
        float t = dot(dd, axis), u = dd.x * axis.y - dd.y * axis.x;
        if (radius > 0.5 && u * u + t * t * invSq > r2) continue;
        // Nodes come front to back: most splats behind are seen without an atomic.
        uint idx = uint(y * uSize.x + x);
        if (zb < depthBits[idx]) atomicMin(depthBits[idx], zb);
      }
    return;
  }
  // Shade only splats that are front-most somewhere (most hidden ones are not).
  bool front = false;
  for (int y = a.y; y <= b.y && !front; ++y)
    for (int x = a.x; x <= b.x; ++x)
      if (z <= uintBitsToFloat(depthBits[y * uSize.x + x]) + nd.boxExt.w) {
        front = true;
        break;
      }
  if (!front) return;
  visibleFlags[nd.slot] = 1u;
  const bool k2 = SPLAT_K2 != 0;
  vec3 albedo, n, d;
  if (k2) {
    vec2 nk[6];
    vec4 ck[6];
    for (int k = 0; k < 6; ++k) {
      nk[k] = readSnorm2(nd.normal + (i * 6u + uint(k)) * 4u);
      ck[k] = readUnorm4(nd.color + (i * 6u + uint(k)) * 4u);
    }
    evalK2(p, tf.eyeLocal.xyz, nk, ck, albedo, n, d);
  } else {
    evalK1(p, tf.eyeLocal.xyz, readSnorm2(nd.normal + i * 4u), readUnorm4(nd.color + i * 4u),
           readUnorm4(nd.back + i * 4u), albedo, n, d);
  }
  if (uClassColors != 0) albedo = k2 ? uClassTintK2 : uClassTint;
  vec3 color = shadeWith(albedo, n, -d, tf.sunLocal.xyz);
  uvec3 c8 = uvec3(clamp(color, 0.0, 1.0) * 255.0 + 0.5);
  for (int y = a.y; y <= b.y; ++y)
    for (int x = a.x; x <= b.x; ++x) {
      vec2 dd = vec2(x, y) + 0.5 - pix;
      float t = dot(dd, axis), u = dd.x * axis.y - dd.y * axis.x;
      if (radius > 0.5 && u * u + t * t * invSq > r2) continue;
      uint idx = uint(y * uSize.x + x);
      if (z > uintBitsToFloat(depthBits[idx]) + nd.boxExt.w) continue;
      atomicAdd(accum[idx].x, c8.r | (c8.g << 16));
      atomicAdd(accum[idx].y, c8.b | (1u << 16));
    }
}

void main() {
  uint group = gl_WorkGroupID.x + uGroupBase;
  Node nd = nodes[groupNode[group]];
  Transform tf = transforms[nd.transform];
  // A workgroup's voxels, 64 at a time: voxel k * 64 + lane of the group's run.
  uint i = group * 64u * uVoxelsPerInvocation + gl_LocalInvocationID.x - nd.first;
  for (uint k = 0u; k < uVoxelsPerInvocation && i < nd.count; ++k, i += 64u) splat(i, nd, tf);
}
