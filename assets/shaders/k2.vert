// K2 voxels: colour and normal for the six axis view directions.
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec2 aN0;
layout(location = 2) in vec2 aN1;
layout(location = 3) in vec2 aN2;
layout(location = 4) in vec2 aN3;
layout(location = 5) in vec2 aN4;
layout(location = 6) in vec2 aN5;
layout(location = 7) in vec4 aC0;
layout(location = 8) in vec4 aC1;
layout(location = 9) in vec4 aC2;
layout(location = 10) in vec4 aC3;
layout(location = 11) in vec4 aC4;
layout(location = 12) in vec4 aC5;
uniform vec3 uEyeLocal;

void main() {
  vec3 p = voxelPosition(aPos), albedo, n, d;
  vec2 nk[6] = vec2[6](aN0, aN1, aN2, aN3, aN4, aN5);
  vec4 ck[6] = vec4[6](aC0, aC1, aC2, aC3, aC4, aC5);
  evalK2(p, uEyeLocal, nk, ck, albedo, n, d);
  emitSplat(p, shade(albedo, n, -d));
}
