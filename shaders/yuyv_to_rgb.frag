#version 330 core
// shaders/yuyv_to_rgb.frag — YUYV 4:2:2 (uploaded as RGBA8, one texel per pixel pair) to RGB.
// Mirrors renderer::framePixelRgb (BT.601 limited range). Runs at camera resolution before the
// distortion pass, which then resamples once, as for every other format.
uniform sampler2D u_yuyv;  // width = frame width / 2; texel = (Y0, U, Y1, V)
uniform float u_frame_h_px;
out vec4 out_color;

void main() {
  // Rows: the target is drawn upside down (row 0 at gl_FragCoord.y = 0.5), so texture row y is
  // frame row y and the distortion pass samples it without a flip.
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 pair = texelFetch(u_yuyv, ivec2(px.x / 2, px.y), 0) * 255.0;
  float luma = 1.164 * (((px.x & 1) == 0 ? pair.r : pair.b) - 16.0);
  float u = pair.g - 128.0;
  float v = pair.a - 128.0;
  vec3 rgb = vec3(luma + 1.596 * v, luma - 0.813 * v - 0.391 * u, luma + 2.018 * u);
  out_color = vec4(clamp(rgb, 0.0, 255.0) / 255.0, 1.0);
}
