// The voxel shaders (fv/format/VoxelShader.h), for both splat paths: albedo and
// viewer-facing normal of a voxel at local position p seen from `eye`.

void evalK1(vec3 p, vec3 eye, vec2 packedNormal, vec4 front, vec4 back, out vec3 albedo, out vec3 n, out vec3 d) {
  d = normalize(p - eye);
  n = octDecode(packedNormal);
  bool isFront = dot(d, n) < 0.0;
  albedo = isFront ? front.rgb : back.rgb;
  n = isFront ? n : -n;
}

// Slots +x, -x, +y, -y, +z, -z, blended by the squared direction cosines.
void evalK2(vec3 p, vec3 eye, vec2 nk[6], vec4 ck[6], out vec3 albedo, out vec3 n, out vec3 d) {
  d = normalize(p - eye);
  vec3 w = d * d;
  int sx = d.x >= 0.0 ? 0 : 1, sy = d.y >= 0.0 ? 2 : 3, sz = d.z >= 0.0 ? 4 : 5;
  albedo = w.x * ck[sx].rgb + w.y * ck[sy].rgb + w.z * ck[sz].rgb;
  vec3 m = w.x * octDecode(nk[sx]) + w.y * octDecode(nk[sy]) + w.z * octDecode(nk[sz]);
  float l = length(m);
  n = l > 1e-12 ? m / l : -d;
  float t = dot(n, d);
  if (t > 0.0) n -= 2.0 * t * d;  // blends can turn away between slots: mirror back
}
