#version 330
// A floor at y = 0 with 0.1 m and 1 m grid lines, anti-aliased with screen-space derivatives, fading with distance.
in vec2 v_xz;
uniform vec2 u_center;
uniform float u_extent;
out vec4 f_color;
float grid(vec2 p, float step, float width) {
    vec2 g = abs(fract(p / step - 0.5) - 0.5) / fwidth(p / step);
    return 1.0 - min(min(g.x, g.y) / width, 1.0);
}
void main() {
    float fine = grid(v_xz, 0.1, 1.0);
    float major = grid(v_xz, 1.0, 1.5);
    vec3 c = vec3(0.80, 0.81, 0.83);
    c = mix(c, vec3(0.62, 0.64, 0.68), fine * 0.6);
    c = mix(c, vec3(0.38, 0.40, 0.46), major);
    float axisx = 1.0 - min(abs(v_xz.y) / fwidth(v_xz.y) / 1.5, 1.0);
    float axisz = 1.0 - min(abs(v_xz.x) / fwidth(v_xz.x) / 1.5, 1.0);
    c = mix(c, vec3(0.75, 0.25, 0.25), axisx);
    c = mix(c, vec3(0.25, 0.35, 0.80), axisz);
    float fade = smoothstep(u_extent, 0.35 * u_extent, length(v_xz - u_center));
    f_color = vec4(mix(vec3(0.93, 0.94, 0.96), c, fade), 1.0);
}
