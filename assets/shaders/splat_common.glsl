// Voxel splats on the raster pipeline: position in the node box, point size from the
// projected voxel.
uniform mat4 uMvp;          // local -> clip
uniform mat4 uModelView;    // local -> eye
uniform vec3 uBoxLo;        // node box, local frame
uniform vec3 uBoxExt;
uniform float uVoxelSize;   // local units
uniform float uPixelScale;  // focal length in pixels times the instance scale
uniform float uSplatScale;  // splat diameter / projected voxel side

out vec3 vColor;

vec3 voxelPosition(vec3 q) { return uBoxLo + q * uBoxExt; }

void emitSplat(vec3 p, vec3 color) {
  vColor = color;
  gl_Position = uMvp * vec4(p, 1.0);
  float depth = max(1e-9, -(uModelView * vec4(p, 1.0)).z);
  gl_PointSize = clamp(uVoxelSize * uPixelScale / depth * uSplatScale, 1.0, 64.0);
}
