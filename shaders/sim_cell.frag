#version 330 core
// shaders/sim_cell.frag — the simulated cell, one ray per camera pixel: the GL twin of
// app::sim::traceRay() (scene.cpp), which stays the reference it is tested against.
// The scene is not read from uniforms: gl_cell_renderer.cpp writes it in as constants right after
// the #version line (N_SPHERES, SPHERE[], ...), so the compiler unrolls every loop over it.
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

// Slab test: entry distance and the entry face's axis and sign; false on a miss or an entry
// beyond t_max.
bool slab(vec3 o, vec3 inv, vec3 lo, vec3 hi, float t_max, out float t_enter, out int axis,
          out float face_sign) {
  float t0 = 0.0, t1 = t_max;
  axis = -1;
  face_sign = 1.0;
  t_enter = 0.0;
  for (int a = 0; a < 3; ++a) {
    float tn = (lo[a] - o[a]) * inv[a], tf = (hi[a] - o[a]) * inv[a];
    float s = -1.0;
    if (tn > tf) {
      float swap = tn;
      tn = tf;
      tf = swap;
      s = 1.0;
    }
    if (tn > t0) {
      t0 = tn;
      axis = a;
      face_sign = s;
    }
    t1 = min(t1, tf);
    if (t0 > t1) return false;
  }
  t_enter = t0;
  return true;
}

bool signInk(int s, float u_mm, float v_mm) {
  float n = float(SIGN_CHARS[s]);
  float cell = min(SIGN_SIZE[s].x / (6.0 * n + 1.0), SIGN_SIZE[s].y / 9.0);
  float x0 = -0.5 * cell * (6.0 * n - 1.0), y0 = 3.5 * cell;
  float gx = (u_mm - x0) / cell, gy = (y0 - v_mm) / cell;
  if (gx < 0.0 || gy < 0.0 || gy >= 7.0) return false;
  int col = int(gx), row = int(gy);
  if (col >= 6 * SIGN_CHARS[s]) return false;
  return texelFetch(u_glyphs, ivec2(col, 7 * s + row), 0).r > 0.5;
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
  for (int i = 0; i < N_SPHERES; ++i) {
    vec3 oc = o - SPHERE[i].xyz;
    float r = SPHERE[i].w;
    float b = dot(oc, d), c = dot(oc, oc) - r * r;
    float disc = b * b - c;
    if (disc < 0.0) continue;
    float t = -b - sqrt(disc);
    if (t > 0.0 && t < best) {
      best = t;
      hit = true;
      colour = SPHERE_COLOUR[i];
      normal = (o + t * d - SPHERE[i].xyz) / r;
    }
  }
  vec3 inv = 1.0 / d;
  for (int g = 0; g < N_GROUPS; ++g) {
    float tg, gs;
    int ga;
    if (!slab(o, inv, GROUP_MIN[g], GROUP_MAX[g], best, tg, ga, gs)) continue;
    for (int i = GROUP_FIRST[g]; i < GROUP_END[g]; ++i) {
      float t, face_sign;
      int axis;
      if (!slab(o, inv, BOX_MIN[i], BOX_MAX[i], best, t, axis, face_sign) || axis < 0 ||
          t >= best)
        continue;
      best = t;
      hit = true;
      colour = BOX_COLOUR[i];
      normal = vec3(0.0);
      normal[axis] = face_sign;
    }
  }
  for (int s = 0; s < N_SIGNS; ++s) {
    vec3 n = cross(SIGN_RIGHT[s], SIGN_UP[s]);
    float denom = dot(n, d);
    if (abs(denom) < 1e-9) continue;
    float t = dot(n, SIGN_CENTRE[s] - o) / denom;
    if (t <= 0.0 || t >= best) continue;
    vec3 p = o + t * d - SIGN_CENTRE[s];
    float u = dot(p, SIGN_RIGHT[s]), v = dot(p, SIGN_UP[s]);
    if (abs(u) > 0.5 * SIGN_SIZE[s].x || abs(v) > 0.5 * SIGN_SIZE[s].y) continue;
    best = t;
    hit = true;
    colour = signInk(s, u, v) ? SIGN_INK[s] : SIGN_BACKGROUND[s];
    normal = denom < 0.0 ? n : -n;
  }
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
