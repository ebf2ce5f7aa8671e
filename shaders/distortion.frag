#version 330 core
// shaders/distortion.frag — the per-frame part of the mapping: precomputed lens ray -> rotation ->
// camera pixel. The lens part (renderer::buildLensTangentTable(), steps 1-2 of docs/distortion.md)
// is a float texture made when the lens is tuned; this mirrors the rest of
// renderer::mapDisplayPixel() (distortion_map.cpp) and core::projectRay() (camera_model.cpp).
// One program per eye, drawn into that eye's viewport: every uniform is the eye's own, so no
// per-pixel eye selection or indexed uniform reads. CAM_MODEL is defined by the renderer before
// compiling (0 none, 1 fisheye, 2 radial-tangential) so the camera model costs no branch.

uniform sampler2D u_frame;          // side-by-side camera frame, RGB (swizzled on upload)
uniform sampler2D u_lens_tangent;   // RG32F, display size, row 0 at the top: lensRay() with A = 1
uniform vec2 u_frame_px;            // its size in pixels
uniform float u_display_h_px;       // to turn gl_FragCoord (y up) into rows (y down)
uniform float u_edge_fade_px;
uniform vec3 u_aberration;          // R, G, B: channel c's tangent is u_aberration[c] * tangent

// Rotation and camera (distortion_map.h EyeMapping).
uniform mat3 u_R_cam_eye;
uniform vec2 u_cam_f_px;
uniform vec2 u_cam_c_px;
uniform vec4 u_cam_d0;              // distortion[0..3]
uniform vec4 u_cam_d1;              // distortion[4..7]
uniform vec2 u_cam_size_px;
uniform float u_cam_x0_px;

out vec4 out_color;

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

// The rest of mapDisplayPixel for one channel: the channel's value, already faded (0 outside).
float sampleChannel(vec2 tangent, int channel) {
  vec3 ray_cam = u_R_cam_eye * vec3(tangent * u_aberration[channel], 1.0);
  vec2 cam_px;
  if (!projectRay(ray_cam, cam_px)) return 0.0;
  vec2 last = u_cam_size_px - 1.0;
  if (!(cam_px.x >= 0.0 && cam_px.x <= last.x && cam_px.y >= 0.0 && cam_px.y <= last.y)) return 0.0;
  float edge_px = min(min(cam_px.x, last.x - cam_px.x), min(cam_px.y, last.y - cam_px.y));
  float weight = u_edge_fade_px > 0.0 ? clamp(edge_px / u_edge_fade_px, 0.0, 1.0) : 1.0;
  vec2 frame_px = vec2(cam_px.x + u_cam_x0_px, cam_px.y);
  // Texel centres are at +0.5 in texture space; OpenCV's pixel centres at integers.
  return weight * texture(u_frame, (frame_px + 0.5) / u_frame_px)[channel];
}

void main() {
  ivec2 px = ivec2(int(gl_FragCoord.x), int(u_display_h_px - gl_FragCoord.y));
  vec2 tangent = texelFetch(u_lens_tangent, px, 0).xy;
  out_color = vec4(sampleChannel(tangent, 0), sampleChannel(tangent, 1),
                   sampleChannel(tangent, 2), 1.0);
}
