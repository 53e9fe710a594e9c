#version 330
in vec3 in_position;
in vec4 in_color;
uniform mat4 u_view_proj;
uniform float u_point_size;
out vec4 v_color;
void main() {
    v_color = in_color;
    gl_PointSize = u_point_size;
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
