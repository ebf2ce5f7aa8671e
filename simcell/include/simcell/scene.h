// simcell/include/simcell/scene.h — the simulated cell's geometry: floor grid, objects, fence and signs.
//
// Robot base frame, millimetres, z up, x forward (away from the robot), y left. The scene is a
// list of analytic primitives so a ray cast per pixel is cheap and exact.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace periscope::simcell {

struct Rgb {
  float r = 0, g = 0, b = 0;  // linear 0..1
};

struct Sphere {
  Eigen::Vector3d centre_mm;
  double radius_mm;
  Rgb colour;
};

struct Box {  // axis-aligned
  Eigen::Vector3d min_mm, max_mm;
  Rgb colour;
};

// A flat rectangle with text: centre, unit right and up vectors, size, glyph height.
struct Sign {
  Eigen::Vector3d centre_mm;
  Eigen::Vector3d right, up;  // unit, orthogonal
  double width_mm, height_mm;
  std::string text;  // capitals, digits, '.', ' '
  Rgb background, ink;
  Eigen::Vector3d normal() const { return right.cross(up); }
};

// Boxes behind one bounding box, so a ray that misses the bound skips them all.
struct BoxGroup {
  std::vector<Box> boxes;
  Eigen::Vector3d min_mm, max_mm;  // bound, set by close()
  void close();
};

struct Scene {
  double floor_tile_mm = 250;
  double floor_half_size_mm = 4000;
  std::vector<Sphere> spheres;
  std::vector<BoxGroup> box_groups;
  std::vector<Sign> signs;
};

// The default cell: a 4 m x 4 m floor grid, a few coloured objects at 0.6-1.8 m in front of the
// robot, a fence behind them and signs with distances, enough to judge depth and motion.
Scene defaultCellScene();

struct Hit {
  double t;  // ray parameter (mm along a unit direction)
  Rgb colour;
};

// Nearest surface along origin + t * dir (dir unit), shaded; nullopt for the sky.
std::optional<Hit> traceRay(const Scene& scene, const Eigen::Vector3d& origin_mm,
                            const Eigen::Vector3d& dir);
Rgb skyColour(const Eigen::Vector3d& dir);

// 5x7 bitmap glyph rows (bit 4 = leftmost column); nullptr for characters it does not have.
const unsigned char* glyph5x7(char c);

}  // namespace periscope::simcell
