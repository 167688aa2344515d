in vec3 vFront;
in vec3 vBack;
out vec4 oColor;

void main() { oColor = vec4(gl_FrontFacing ? vFront : vBack, 1.0); }
