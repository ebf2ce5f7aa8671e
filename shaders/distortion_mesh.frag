#version 330 core
// shaders/distortion_mesh.frag — the distortion mesh's pixels: the camera-pixel position of each
// colour channel comes interpolated from the mesh's vertices (distortion_mesh.vert); this tests it,
// fades it near the image edge and samples, as the end of renderer::mapDisplayPixel() does.

uniform sampler2D u_frame;      // side-by-side camera frame, RGB (swizzled on upload)
uniform vec2 u_frame_px;        // its size in pixels
uniform float u_edge_fade_px;
uniform vec2 u_cam_size_px;
uniform float u_cam_x0_px;

noperspective in vec2 v_cam_px_r;
noperspective in vec2 v_cam_px_g;
noperspective in vec2 v_cam_px_b;
noperspective in vec3 v_valid;

out vec4 out_color;

float sampleChannel(vec2 interpolated_px, float valid, int channel) {
  // Interpolation leaves float rounding of ~1e-5 px; snapping to 1/512 px (finer than the
  // sampler's 1/256 weight steps) makes whole-pixel positions whole, so a 1:1 mapping copies
  // the frame exactly, as the reference does.
  vec2 cam_px = floor(interpolated_px * 512.0 + 0.5) * (1.0 / 512.0);
  vec2 last = u_cam_size_px - 1.0;
  if (!(valid > 0.0 && cam_px.x >= 0.0 && cam_px.x <= last.x && cam_px.y >= 0.0 &&
        cam_px.y <= last.y))
    return 0.0;
  float edge_px = min(min(cam_px.x, last.x - cam_px.x), min(cam_px.y, last.y - cam_px.y));
  float weight = u_edge_fade_px > 0.0 ? clamp(edge_px / u_edge_fade_px, 0.0, 1.0) : 1.0;
  vec2 frame_px = vec2(cam_px.x + u_cam_x0_px, cam_px.y);
  // Texel centres are at +0.5 in texture space; OpenCV's pixel centres at integers.
  return weight * texture(u_frame, (frame_px + 0.5) / u_frame_px)[channel];
}

void main() {
  out_color = vec4(sampleChannel(v_cam_px_r, v_valid.x, 0), sampleChannel(v_cam_px_g, v_valid.y, 1),
                   sampleChannel(v_cam_px_b, v_valid.z, 2), 1.0);
}
