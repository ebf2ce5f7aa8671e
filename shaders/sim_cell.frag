#version 330 core
// shaders/sim_cell.frag — the simulated cell, one ray per camera pixel: the GL twin of
// app::sim::traceRay() (scene.cpp), which stays the reference it is tested against.
// The scene is not read from uniforms: gl_virtual_camera.cpp writes it in as constants right after
// the #version line (N_SPHERES, SPHERE[], ...) and the box tests as straight-line code
// (CELL_SPHERE_TESTS, CELL_BOX_TESTS, CELL_SIGN_TESTS), so no pixel indexes an array at run time. Software GL (llvmpipe) runs every
// branch of every pixel, so the code avoids work per test: one glyph lookup, vector slabs.
// Drawn once per eye into that eye's half of a 2w x h target; row 0 of the target is image row 0.

uniform sampler2D u_rays;     // RGB32F, 2w x h: each pixel's unit ray in its eye's ray frame
uniform sampler2D u_glyphs;   // R8: sign s's ink in rows 7s..7s+6, column 6 * char + glyph column
uniform mat3 u_R_base_ray;    // this eye's ray frame -> robot base frame
uniform vec3 u_origin_mm;     // this eye's optical centre in the base frame

out vec4 out_color;

const vec3 kLightDir = normalize(vec3(-0.4, 0.3, 0.85));

vec3 shade(vec3 c, vec3 normal, float t_mm) {
  float lambert = 0.35 + 0.65 * max(0.0, dot(normal, kLightDir));
  float fog = 1.0 / (1.0 + t_mm * (1.0 / 9000.0));
  return c * (lambert * fog) + 0.55 * (1.0 - fog);
}

vec3 skyColour(vec3 d) {
  float k = 0.5 + 0.5 * clamp(d.z, -1.0, 1.0);
  return vec3(0.55 + 0.15 * k, 0.65 + 0.2 * k, 0.8 + 0.15 * k);
}

// Slab test, the vector form of scene.cpp's slab(): the entry distance (<= 0 when the ray starts
// inside) and the exit distance, capped at t_max.
void slab(vec3 o, vec3 inv, vec3 lo, vec3 hi, float t_max, out vec3 t_near, out float t_enter,
          out float t_exit) {
  vec3 tn = (lo - o) * inv, tf = (hi - o) * inv;
  t_near = min(tn, tf);
  vec3 t_far = max(tn, tf);
  t_enter = max(max(t_near.x, t_near.y), t_near.z);
  t_exit = min(min(t_far.x, t_far.y), min(t_far.z, t_max));
}

void sphereTest(int i, vec3 o, vec3 d, inout float best, inout bool hit, inout vec3 colour,
                inout vec3 normal) {
  vec3 oc = o - SPHERE[i].xyz;
  float r = SPHERE[i].w;
  float b = dot(oc, d), c = dot(oc, oc) - r * r;
  float disc = b * b - c;
  float t = -b - sqrt(max(disc, 0.0));
  if (disc < 0.0 || !(t > 0.0 && t < best)) return;
  best = t;
  hit = true;
  colour = SPHERE_COLOUR[i];
  normal = (o + t * d - SPHERE[i].xyz) / r;
}

// A sign nearer than `best`: remembers its colours and glyph cell (the ink is read once, later).
void signTest(int s, vec3 o, vec3 d, inout float best, inout bool hit, inout vec3 normal,
              inout bool on_sign, inout bool maybe_ink, inout ivec2 ink_texel,
              inout vec3 sign_background, inout vec3 sign_ink) {
  vec3 n = cross(SIGN_RIGHT[s], SIGN_UP[s]);
  float denom = dot(n, d);
  float t = dot(n, SIGN_CENTRE[s] - o) / denom;
  vec3 p = o + t * d - SIGN_CENTRE[s];
  float u = dot(p, SIGN_RIGHT[s]), v = dot(p, SIGN_UP[s]);
  if (abs(denom) < 1e-9 || t <= 0.0 || t >= best || abs(u) > 0.5 * SIGN_SIZE[s].x ||
      abs(v) > 0.5 * SIGN_SIZE[s].y)
    return;
  best = t;
  hit = true;
  on_sign = true;
  sign_background = SIGN_BACKGROUND[s];
  sign_ink = SIGN_INK[s];
  normal = denom < 0.0 ? n : -n;
  // signInk() up to the glyph lookup: text centred, one line, cells 6 wide x 9 tall.
  float chars = float(SIGN_CHARS[s]);
  float cell = min(SIGN_SIZE[s].x / (6.0 * chars + 1.0), SIGN_SIZE[s].y / 9.0);
  float gx = (u + 0.5 * cell * (6.0 * chars - 1.0)) / cell, gy = (3.5 * cell - v) / cell;
  int col = int(gx), row = int(gy);
  maybe_ink = gx >= 0.0 && gy >= 0.0 && gy < 7.0 && col < 6 * SIGN_CHARS[s];
  ink_texel = ivec2(col, 7 * s + row);
}

bool groupTest(int g, vec3 o, vec3 inv, float best) {
  vec3 t_near;
  float t_enter, t_exit;
  slab(o, inv, GROUP_MIN[g], GROUP_MAX[g], best, t_near, t_enter, t_exit);
  return max(t_enter, 0.0) <= t_exit;
}

void boxTest(int i, vec3 o, vec3 inv, vec3 d, inout float best, inout bool hit, inout vec3 colour,
             inout vec3 normal) {
  vec3 t_near;
  float t_enter, t_exit;
  slab(o, inv, BOX_MIN[i], BOX_MAX[i], best, t_near, t_enter, t_exit);
  // Entered from outside (scene.cpp: an entry face exists), before the exit and the best.
  if (!(t_enter > 0.0 && t_enter <= t_exit && t_enter < best)) return;
  best = t_enter;
  hit = true;
  colour = BOX_COLOUR[i];
  // The entry face: the first axis whose slab is entered last, facing against the ray.
  vec3 face = vec3(equal(t_near, vec3(t_enter)));
  face.y *= 1.0 - face.x;
  face.z *= (1.0 - face.x) * (1.0 - face.y);
  normal = face * -sign(d);
}

// Nearest surface along o + t d, shaded; the sky where there is none.
vec3 trace(vec3 o, vec3 d) {
  float best = 1e30;  // "no hit yet"; every distance in the cell is far below it
  vec3 colour = vec3(0.0);
  vec3 normal = vec3(0.0, 0.0, 1.0);
  bool hit = false;
  if (d.z < -1e-9) {
    float t = -o.z / d.z;
    if (t > 0.0) {
      vec3 p = o + t * d;
      if (abs(p.x) < FLOOR_HALF_MM && abs(p.y) < FLOOR_HALF_MM) {
        best = t;
        hit = true;
        vec2 u = p.xy / FLOOR_TILE_MM;
        vec2 iu = floor(u);
        vec2 f = u - iu;
        bool dark = ((int(iu.x) + int(iu.y)) & 1) != 0;
        bool line = f.x < 0.03 || f.y < 0.03;
        float g = line ? 0.15 : (dark ? 0.45 : 0.7);
        colour = vec3(g);
        if (abs(p.y) < 8.0 && p.x > 0.0) colour = vec3(0.9, 0.1, 0.1);  // x axis marking
      }
    }
  }
  CELL_SPHERE_TESTS  // sphereTest() per sphere
  vec3 inv = 1.0 / d;
  CELL_BOX_TESTS  // groupTest() and boxTest() per group and box, constant indices
  // Signs: the nearest one's glyph cell is remembered and its ink read once, after the tests.
  bool on_sign = false, maybe_ink = false;
  ivec2 ink_texel = ivec2(0);
  vec3 sign_background = vec3(0.0), sign_ink = vec3(0.0);
  CELL_SIGN_TESTS  // signTest() per sign
  if (on_sign)
    colour = maybe_ink && texelFetch(u_glyphs, ink_texel, 0).r > 0.5 ? sign_ink : sign_background;
  return hit ? shade(colour, normal, best) : skyColour(d);
}

void main() {
  vec3 ray = texelFetch(u_rays, ivec2(gl_FragCoord.xy), 0).xyz;
  if (ray.z == 0.0) {  // no ray through this pixel (outside the camera model)
    out_color = vec4(0.0, 0.0, 0.0, 1.0);
    return;
  }
  out_color = vec4(clamp(trace(u_origin_mm, u_R_base_ray * ray), 0.0, 1.0), 1.0);
}
