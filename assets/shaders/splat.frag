// Round splats: the disc inscribed in the point sprite.
in vec3 vColor;
out vec4 oColor;

void main() {
  vec2 c = gl_PointCoord * 2.0 - 1.0;
  if (dot(c, c) > 1.0) discard;
  oColor = vec4(vColor, 1.0);
}
