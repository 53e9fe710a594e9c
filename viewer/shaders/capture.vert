// Transform feedback: the skinned positions come back to the CPU, so tests compare them with rig.skinning.
out vec3 out_position;
out vec3 out_normal;
void main() {
    skin(out_position, out_normal);
}
