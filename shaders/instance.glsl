// One object of the frame (src/gpu_data.rs `InstanceData`): eye-relative placement and material.
struct Instance {
    mat4 world_from_model;
    vec4 normal_from_model[3];  // columns of the inverse transpose, computed on the CPU
    vec4 base_color;            // rgb
    vec4 material;              // x = kd, y = ks, z = shininess, w = sign of det(model)
};
