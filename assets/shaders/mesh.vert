// A plain indexed mesh (the simplification peers of fv-bench): float positions
// relative to the mesh origin, lit exactly as leaf triangles (leaf.vert).
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec2 aNormal;
layout(location = 2) in vec4 aColor;

uniform mat4 uMvp;
uniform vec3 uEyeLocal;

out vec3 vFront;
out vec3 vBack;

void main() {
  vec3 n = octDecode(aNormal);
  vec3 toEye = normalize(uEyeLocal - aPos);
  vFront = shade(aColor.rgb, n, toEye);
  vBack = shade(aColor.rgb, -n, toEye);
  gl_Position = uMvp * vec4(aPos, 1.0);
}
