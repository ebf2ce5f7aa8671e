#version 330 core
// shaders/distortion_mesh.vert — the per-frame part of the mapping at the vertices of a distortion
// mesh (the Oculus SDK's way): each vertex carries its lens tangent (buildLensMesh(), steps 1-2 of
// docs/distortion.md, made when the lens is tuned); this applies the rotation and the camera model
// per colour channel, as shaders/distortion.frag does per pixel, and the rasteriser interpolates
// the three camera-pixel positions linearly across each cell. One program per eye, drawn into that
// eye's viewport; CAM_MODEL is defined by the renderer before compiling (0 none, 1 fisheye,
// 2 radial-tangential).

layout(location = 0) in vec2 a_viewport_px;  // window position in this eye's viewport (y up)
layout(location = 1) in vec2 a_tangent;      // lensRay() there with every aberration scale 1

uniform vec2 u_viewport_px;   // this eye's viewport size
uniform vec3 u_aberration;    // R, G, B: channel c's tangent is u_aberration[c] * tangent
uniform mat3 u_R_cam_eye;
uniform vec2 u_cam_f_px;
uniform vec2 u_cam_c_px;
uniform vec4 u_cam_d0;        // distortion[0..3]
uniform vec4 u_cam_d1;        // distortion[4..7]

// Camera pixel of each channel (in the eye's image), and whether the model has one: 1, or a large
// negative number so that every pixel of a cell touching a vertex without a pixel reads < 0.
noperspective out vec2 v_cam_px_r;
noperspective out vec2 v_cam_px_g;
noperspective out vec2 v_cam_px_b;
noperspective out vec3 v_valid;

bool projectRay(vec3 ray, out vec2 px) {
  px = vec2(0.0);
  if (!(ray.z > 0.0)) return false;
  vec2 n = ray.xy / ray.z;
  vec2 d = n;
  vec4 k = u_cam_d0;
#if CAM_MODEL == 1
  float r = length(n);
  if (r > 1e-12) {
    float theta = atan(r);
    float t2 = theta * theta, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
    float slope = 1.0 + 3.0 * k.x * t2 + 5.0 * k.y * t4 + 7.0 * k.z * t6 + 9.0 * k.w * t8;
    float theta_d = theta * (1.0 + k.x * t2 + k.y * t4 + k.z * t6 + k.w * t8);
    if (slope <= 0.0) return false;
    d = n * (theta_d / r);
  }
#elif CAM_MODEL == 2
  vec4 k2 = u_cam_d1;  // k3, k4, k5, k6
  float x = n.x, y = n.y;
  float r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  float radial = (1.0 + k.x * r2 + k.y * r4 + k2.x * r6) / (1.0 + k2.y * r2 + k2.z * r4 + k2.w * r6);
  d = vec2(x * radial + 2.0 * k.z * x * y + k.w * (r2 + 2.0 * x * x),
           y * radial + k.z * (r2 + 2.0 * y * y) + 2.0 * k.w * x * y);
#endif
  px = u_cam_f_px * d + u_cam_c_px;
  return true;
}

float channelPx(int channel, out vec2 cam_px) {
  vec3 ray_cam = u_R_cam_eye * vec3(a_tangent * u_aberration[channel], 1.0);
  return projectRay(ray_cam, cam_px) ? 1.0 : -1e6;
}

void main() {
  gl_Position = vec4(a_viewport_px / u_viewport_px * 2.0 - 1.0, 0.0, 1.0);
  v_valid = vec3(channelPx(0, v_cam_px_r), channelPx(1, v_cam_px_g), channelPx(2, v_cam_px_b));
}
