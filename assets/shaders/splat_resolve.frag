// Writes the averaged splat colours and their depths into the frame; the depth test
// against the raster depth keeps whichever is nearer.
layout(std430, binding = 0) buffer Depth { uint depthBits[]; };
layout(std430, binding = 1) buffer Accum { uvec2 accum[]; };  // R | G << 16, B | count << 16
uniform ivec2 uSize;
uniform float uNear;
out vec4 oColor;

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  uint idx = uint(p.y * uSize.x + p.x);
  uvec2 a = accum[idx];
  uint count = a.y >> 16;
  if (count == 0u) discard;
  oColor = vec4(vec3(a.x & 0xFFFFu, a.x >> 16, a.y & 0xFFFFu) / (255.0 * float(count)), 1.0);
  gl_FragDepth = uNear / uintBitsToFloat(depthBits[idx]);
}
