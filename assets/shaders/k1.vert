// K1a / K1b voxels: a plane with front and back materials (two-sided Lambert).
layout(location = 0) in vec3 aPos;     // unorm16 x3 in the node box
layout(location = 1) in vec2 aNormal;  // octahedral snorm16 x2
layout(location = 2) in vec4 aFront;   // RGBA8
layout(location = 3) in vec4 aBack;
uniform vec3 uEyeLocal;

void main() {
  vec3 p = voxelPosition(aPos), albedo, n, d;
  evalK1(p, uEyeLocal, aNormal, aFront, aBack, albedo, n, d);
  emitSplat(p, shade(albedo, n, -d));
}
