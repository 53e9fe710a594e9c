#version 330
in vec2 in_xz;
uniform mat4 u_view_proj;
uniform vec2 u_center;
uniform float u_extent;
out vec2 v_xz;
void main() {
    v_xz = u_center + in_xz * u_extent;
    gl_Position = u_view_proj * vec4(v_xz.x, 0.0, v_xz.y, 1.0);
}
