// Node boxes: occlusion-query proxies and the overlay.
layout(location = 0) in vec3 aCorner;  // 0 or 1 per axis

uniform mat4 uMvp;
uniform vec3 uBoxLo;
uniform vec3 uBoxExt;

void main() { gl_Position = uMvp * vec4(uBoxLo + aCorner * uBoxExt, 1.0); }
