// Leaf triangles: positions on the tree's 21-bit grid (fv/format/LeafGrid.h).
// Lit per vertex, for both faces (two-sided); the fragment picks by facing. Fewer
// varyings than per-pixel lighting: triangle setup dominates on llvmpipe, and leaf
// triangles are a few pixels at most once refinement reaches them.
layout(location = 0) in uvec2 aGrid;
layout(location = 1) in vec2 aNormal;
layout(location = 2) in vec4 aColor;

uniform mat4 uMvp;
uniform float uQuantStep;
uniform vec3 uEyeLocal;

out vec3 vFront;
out vec3 vBack;

void main() {
  uvec3 g = uvec3(aGrid.x & 0x1FFFFFu, (aGrid.x >> 21) | ((aGrid.y & 0x3FFu) << 11), (aGrid.y >> 10) & 0x1FFFFFu);
  vec3 p = vec3(g) * uQuantStep;
  vec3 n = octDecode(aNormal);
  vec3 toEye = normalize(uEyeLocal - p);
  vFront = shade(aColor.rgb, n, toEye);
  vBack = shade(aColor.rgb, -n, toEye);
  gl_Position = uMvp * vec4(p, 1.0);
}
