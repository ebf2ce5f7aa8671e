// simcell/src/scene.cpp — the default cell and the analytic ray cast with simple shading.
#include "simcell/scene.h"

#include <cmath>
#include <limits>

namespace periscope::simcell {
namespace {

const Eigen::Vector3d kLightDir = Eigen::Vector3d(-0.4, 0.3, 0.85).normalized();

Rgb shade(Rgb c, const Eigen::Vector3d& normal, double t_mm) {
  const double lambert = 0.35 + 0.65 * std::max(0.0, normal.dot(kLightDir));
  const double fog = 1.0 / (1.0 + t_mm * (1.0 / 9000.0));  // distance cue, cheaper than exp
  const auto f = [&](float ch) {
    return static_cast<float>(ch * lambert * fog + 0.55 * (1 - fog));
  };
  return {f(c.r), f(c.g), f(c.b)};
}

struct Glyph {
  char c;
  unsigned char rows[7];
};

constexpr Glyph kFont[] = {
    {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},
    {'2', {14, 17, 1, 2, 4, 8, 31}},     {'3', {30, 1, 1, 14, 1, 1, 30}},
    {'4', {2, 6, 10, 18, 31, 2, 2}},     {'5', {31, 16, 30, 1, 1, 17, 14}},
    {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},
    {'8', {14, 17, 17, 14, 17, 17, 14}}, {'9', {14, 17, 17, 15, 1, 2, 12}},
    {'.', {0, 0, 0, 0, 0, 12, 12}},      {'A', {14, 17, 17, 31, 17, 17, 17}},
    {'C', {14, 17, 16, 16, 16, 17, 14}}, {'E', {31, 16, 16, 30, 16, 16, 31}},
    {'F', {31, 16, 16, 30, 16, 16, 16}}, {'G', {14, 17, 16, 23, 17, 17, 15}},
    {'H', {17, 17, 17, 31, 17, 17, 17}}, {'I', {14, 4, 4, 4, 4, 4, 14}},
    {'L', {16, 16, 16, 16, 16, 16, 31}}, {'M', {17, 27, 21, 21, 17, 17, 17}},
    {'N', {17, 25, 21, 19, 17, 17, 17}}, {'O', {14, 17, 17, 17, 17, 17, 14}},
    {'P', {30, 17, 17, 30, 16, 16, 16}}, {'R', {30, 17, 17, 30, 20, 18, 17}},
    {'S', {15, 16, 16, 14, 1, 1, 30}},   {'T', {31, 4, 4, 4, 4, 4, 4}},
    {'X', {17, 17, 10, 4, 10, 17, 17}},  {'Y', {17, 17, 10, 4, 4, 4, 4}},
    {'Z', {31, 1, 2, 4, 8, 16, 31}},     {'+', {0, 4, 4, 31, 4, 4, 0}},
    {'-', {0, 0, 0, 31, 0, 0, 0}},
};

bool signInk(const Sign& s, double u_mm, double v_mm) {
  // Text is centred, one line, glyph cells 6 wide x 9 tall (1 px spacing around 5x7).
  const int n = static_cast<int>(s.text.size());
  const double cell = std::min(s.width_mm / (6.0 * n + 1), s.height_mm / 9.0);
  const double x0 = -0.5 * cell * (6.0 * n - 1), y0 = 3.5 * cell;
  const double gx = (u_mm - x0) / cell, gy = (y0 - v_mm) / cell;
  if (gx < 0 || gy < 0 || gy >= 7) return false;
  const int col = static_cast<int>(gx), row = static_cast<int>(gy);
  const int ch = col / 6, cx = col % 6;
  if (ch >= n || cx >= 5) return false;
  const unsigned char* rows = glyph5x7(s.text[static_cast<std::size_t>(ch)]);
  return rows && ((rows[row] >> (4 - cx)) & 1);
}

// Slab test: entry distance and the entry face's axis and sign; false if the ray misses or
// enters beyond `t_max`.
bool slab(const Eigen::Vector3d& o, const Eigen::Vector3d& inv, const Eigen::Vector3d& lo,
          const Eigen::Vector3d& hi, double t_max, double& t_enter, int& axis, double& sign) {
  double t0 = 0, t1 = t_max;
  axis = -1;
  for (int a = 0; a < 3; ++a) {
    double tn = (lo[a] - o[a]) * inv[a], tf = (hi[a] - o[a]) * inv[a];
    double s = -1;
    if (tn > tf) {
      std::swap(tn, tf);
      s = 1;
    }
    if (tn > t0) {
      t0 = tn;
      axis = a;
      sign = s;
    }
    t1 = std::min(t1, tf);
    if (t0 > t1) return false;
  }
  t_enter = t0;
  return true;
}

}  // namespace

void BoxGroup::close() {
  min_mm = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  max_mm = -min_mm;
  for (const Box& b : boxes) {
    min_mm = min_mm.cwiseMin(b.min_mm);
    max_mm = max_mm.cwiseMax(b.max_mm);
  }
}

const unsigned char* glyph5x7(char c) {
  for (const Glyph& g : kFont)
    if (g.c == c) return g.rows;
  return nullptr;
}

Scene defaultCellScene() {
  Scene s;
  s.spheres = {
      {{700, 250, 120}, 120, {0.85f, 0.15f, 0.12f}},
      {{1100, -350, 200}, 200, {0.15f, 0.65f, 0.2f}},
      {{1600, 500, 300}, 300, {0.2f, 0.3f, 0.9f}},
  };
  BoxGroup objects;
  objects.boxes = {
      {{850, -150, 0}, {1050, 50, 450}, {0.95f, 0.8f, 0.1f}},
      {{600, -600, 0}, {700, -500, 700}, {0.9f, 0.45f, 0.1f}},
      {{1300, 100, 0}, {1450, 250, 900}, {0.7f, 0.2f, 0.7f}},
  };
  objects.close();
  s.box_groups.push_back(std::move(objects));
  // Fence at x = 2200: posts every 500 mm and two rails.
  BoxGroup fence_group;
  const Rgb fence{0.95f, 0.85f, 0.15f};
  for (int y = -2000; y <= 2000; y += 500) {
    fence_group.boxes.push_back({{2200, y - 25.0, 0}, {2250, y + 25.0, 1200}, fence});
  }
  fence_group.boxes.push_back({{2210, -2000, 550}, {2240, 2000, 600}, fence});
  fence_group.boxes.push_back({{2210, -2000, 1100}, {2240, 2000, 1150}, fence});
  fence_group.close();
  s.box_groups.push_back(std::move(fence_group));
  const Eigen::Vector3d facing_robot_right(0, -1, 0), up(0, 0, 1);
  s.signs.push_back({{2600, 0, 1500},
                     facing_robot_right,
                     up,
                     1800,
                     300,
                     "PERISCOPE CELL",
                     {0.1f, 0.1f, 0.12f},
                     {1, 1, 1}});
  for (int d = 500; d <= 2000; d += 500) {
    char text[8];
    std::snprintf(text, sizeof text, "%d.%dM", d / 1000, (d % 1000) / 100);
    // Flat on the floor, readable from the robot, left of centre.
    s.signs.push_back({{double(d), 700, 1},
                       facing_robot_right,
                       Eigen::Vector3d(1, 0, 0),
                       300,
                       80,
                       text,
                       {0.95f, 0.95f, 0.95f},
                       {0.05f, 0.05f, 0.05f}});
  }
  return s;
}

Rgb skyColour(const Eigen::Vector3d& dir) {
  const float k = static_cast<float>(0.5 + 0.5 * std::clamp(dir.z(), -1.0, 1.0));
  return {0.55f + 0.15f * k, 0.65f + 0.2f * k, 0.8f + 0.15f * k};
}

std::optional<Hit> traceRay(const Scene& scene, const Eigen::Vector3d& o,
                            const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  Rgb colour;
  Eigen::Vector3d normal(0, 0, 1);
  bool hit = false;

  if (d.z() < -1e-9) {
    const double t = -o.z() / d.z();
    if (t > 0) {
      const Eigen::Vector3d p = o + t * d;
      if (std::abs(p.x()) < scene.floor_half_size_mm &&
          std::abs(p.y()) < scene.floor_half_size_mm) {
        best = t;
        hit = true;
        const double tile = scene.floor_tile_mm;
        const double ux = p.x() / tile + 1000, uy = p.y() / tile + 1000;  // positive for the cast
        const long ix = static_cast<long>(ux), iy = static_cast<long>(uy);
        const bool dark = ((ix + iy) & 1) != 0;
        const double fx = ux - double(ix), fy = uy - double(iy);
        const bool line = fx < 0.03 || fy < 0.03;
        const float g = line ? 0.15f : (dark ? 0.45f : 0.7f);
        colour = {g, g, g};
        if (std::abs(p.y()) < 8 && p.x() > 0) colour = {0.9f, 0.1f, 0.1f};  // x axis marking
        normal = Eigen::Vector3d(0, 0, 1);
      }
    }
  }
  for (const Sphere& s : scene.spheres) {
    const Eigen::Vector3d oc = o - s.centre_mm;
    const double b = oc.dot(d), c = oc.squaredNorm() - s.radius_mm * s.radius_mm;
    const double disc = b * b - c;
    if (disc < 0) continue;
    const double t = -b - std::sqrt(disc);
    if (t > 0 && t < best) {
      best = t;
      hit = true;
      colour = s.colour;
      normal = (o + t * d - s.centre_mm) / s.radius_mm;
    }
  }
  const Eigen::Vector3d inv = d.cwiseInverse();
  for (const BoxGroup& g : scene.box_groups) {
    double tg;
    int ga;
    double gs;
    if (!slab(o, inv, g.min_mm, g.max_mm, best, tg, ga, gs)) continue;
    for (const Box& bx : g.boxes) {
      double t;
      int axis;
      double sign = 1;
      if (!slab(o, inv, bx.min_mm, bx.max_mm, best, t, axis, sign) || axis < 0 || t >= best)
        continue;
      best = t;
      hit = true;
      colour = bx.colour;
      normal = Eigen::Vector3d::Zero();
      normal[axis] = sign;
    }
  }
  for (const Sign& s : scene.signs) {
    const Eigen::Vector3d n = s.normal();
    const double denom = n.dot(d);
    if (std::abs(denom) < 1e-9) continue;
    const double t = n.dot(s.centre_mm - o) / denom;
    if (t <= 0 || t >= best) continue;
    const Eigen::Vector3d p = o + t * d - s.centre_mm;
    const double u = p.dot(s.right), v = p.dot(s.up);
    if (std::abs(u) > 0.5 * s.width_mm || std::abs(v) > 0.5 * s.height_mm) continue;
    best = t;
    hit = true;
    colour = signInk(s, u, v) ? s.ink : s.background;
    normal = denom < 0 ? n : -n;
  }
  if (!hit) return std::nullopt;
  return Hit{best, shade(colour, normal, best)};
}

}  // namespace periscope::simcell
