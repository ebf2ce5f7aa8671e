#version 330 core
// shaders/distortion_direct.frag — the whole mapping per pixel, lens included (renderer.lens_table
// = false): display pixel -> lens ray -> rotation -> camera pixel. distortion.frag is the fast path.
// Mirrors renderer::lensRay() (lens_model.cpp), renderer::mapDisplayPixel() (distortion_map.cpp)
// and core::projectRay() (camera_model.cpp) line for line; docs/distortion.md has the formula.
// Per-eye uniforms are arrays indexed by eye (0 left, 1 right).

uniform sampler2D u_frame;     // side-by-side camera frame, RGB (swizzled on upload)
uniform vec2 u_frame_px;       // its size in pixels
uniform float u_display_h_px;  // to turn gl_FragCoord (y up) into rows (y down)
uniform float u_edge_fade_px;

// Lens (lens_model.h EyeLens).
uniform float u_viewport_x0_px[2];
uniform vec2 u_viewport_px[2];
uniform vec2 u_viewport_m[2];
uniform vec2 u_center_m[2];
uniform float u_warp_scale_m[2];
uniform float u_eye_to_screen_m[2];
uniform vec4 u_k[2];           // a, b, c, d
uniform vec3 u_aberration[2];  // R, G, B

// Rotation and camera (distortion_map.h EyeMapping).
uniform mat3 u_R_cam_eye[2];
uniform int u_cam_model[2];    // 0 none, 1 fisheye, 2 radial-tangential
uniform vec2 u_cam_f_px[2];
uniform vec2 u_cam_c_px[2];
uniform vec4 u_cam_d0[2];      // distortion[0..3]
uniform vec4 u_cam_d1[2];      // distortion[4..7]
uniform vec2 u_cam_size_px[2];
uniform float u_cam_x0_px[2];

out vec4 out_color;

vec2 lensRay(int eye, vec2 pixel, int channel) {
  vec2 screen_m = (pixel + 0.5) / u_viewport_px[eye] * u_viewport_m[eye];
  vec2 r = (screen_m - u_center_m[eye]) / u_warp_scale_m[eye];
  float r_mag = length(r);
  vec4 k = u_k[eye];
  float scale = k.w + k.z * r_mag + k.y * r_mag * r_mag + k.x * r_mag * r_mag * r_mag;
  vec2 displaced_m = r * scale * u_warp_scale_m[eye] * u_aberration[eye][channel];
  return displaced_m / u_eye_to_screen_m[eye];
}

bool projectRay(int eye, vec3 ray, out vec2 px) {
  px = vec2(0.0);
  if (!(ray.z > 0.0)) return false;
  vec2 n = ray.xy / ray.z;
  vec2 d = n;
  vec4 k = u_cam_d0[eye];
  if (u_cam_model[eye] == 1) {
    float r = length(n);
    if (r > 1e-12) {
      float theta = atan(r);
      float t2 = theta * theta, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
      float slope = 1.0 + 3.0 * k.x * t2 + 5.0 * k.y * t4 + 7.0 * k.z * t6 + 9.0 * k.w * t8;
      float theta_d = theta * (1.0 + k.x * t2 + k.y * t4 + k.z * t6 + k.w * t8);
      if (slope <= 0.0) return false;
      d = n * (theta_d / r);
    }
  } else if (u_cam_model[eye] == 2) {
    vec4 k2 = u_cam_d1[eye];  // k3, k4, k5, k6
    float x = n.x, y = n.y;
    float r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    float radial = (1.0 + k.x * r2 + k.y * r4 + k2.x * r6) / (1.0 + k2.y * r2 + k2.z * r4 + k2.w * r6);
    d = vec2(x * radial + 2.0 * k.z * x * y + k.w * (r2 + 2.0 * x * x),
             y * radial + k.z * (r2 + 2.0 * y * y) + 2.0 * k.w * x * y);
  }
  px = u_cam_f_px[eye] * d + u_cam_c_px[eye];
  return true;
}

// mapDisplayPixel for one channel: the channel's value, already faded (0 outside).
float sampleChannel(int eye, vec2 pixel, int channel) {
  vec2 tangent = lensRay(eye, pixel, channel);
  vec3 ray_cam = u_R_cam_eye[eye] * vec3(tangent, 1.0);
  vec2 cam_px;
  if (!projectRay(eye, ray_cam, cam_px)) return 0.0;
  vec2 last = u_cam_size_px[eye] - 1.0;
  if (!(cam_px.x >= 0.0 && cam_px.x <= last.x && cam_px.y >= 0.0 && cam_px.y <= last.y)) return 0.0;
  float edge_px = min(min(cam_px.x, last.x - cam_px.x), min(cam_px.y, last.y - cam_px.y));
  float weight = u_edge_fade_px > 0.0 ? clamp(edge_px / u_edge_fade_px, 0.0, 1.0) : 1.0;
  vec2 frame_px = vec2(cam_px.x + u_cam_x0_px[eye], cam_px.y);
  // Texel centres are at +0.5 in texture space; OpenCV's pixel centres at integers.
  return weight * texture(u_frame, (frame_px + 0.5) / u_frame_px)[channel];
}

void main() {
  vec2 px = vec2(gl_FragCoord.x - 0.5, u_display_h_px - gl_FragCoord.y - 0.5);
  int eye = px.x >= u_viewport_x0_px[1] ? 1 : 0;
  vec2 pixel = vec2(px.x - u_viewport_x0_px[eye], px.y);
  out_color = vec4(sampleChannel(eye, pixel, 0), sampleChannel(eye, pixel, 1),
                   sampleChannel(eye, pixel, 2), 1.0);
}
