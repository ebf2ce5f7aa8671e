// renderer/src/distortion_map.cpp — the per-pixel mapping and the CPU reference renderer.
#include "renderer/distortion_map.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace periscope::renderer {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

std::string sizeText(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

}  // namespace

Eigen::Matrix3d viewRotationFromYawPitchRollDeg(double yaw_deg, double pitch_deg, double roll_deg) {
  return (Eigen::AngleAxisd(yaw_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pitch_deg * kDegToRad, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll_deg * kDegToRad, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Matrix3d composeEyeRotation(const core::EyeCamera& camera, const Eigen::Matrix3d& delta_R,
                                   double alignment_deg) {
  const Eigen::Matrix3d align =
      Eigen::AngleAxisd(alignment_deg * kDegToRad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return camera.R_rect_cam.transpose() * delta_R * align;
}

core::Result<DistortionSetup> makeDistortionSetup(const HmdProfile& profile,
                                                  const core::StereoCalibration& calibration,
                                                  const ViewOptions& view) {
  if (auto st = validateProfile(profile); !st) return st.error();
  const auto& l = calibration.left.intrinsics;
  const auto& r = calibration.right.intrinsics;
  if (l.width_px != r.width_px || l.height_px != r.height_px)
    return core::Error{"camera calibration '" + calibration.origin + "': left eye " +
                       sizeText(l.width_px, l.height_px) + " and right eye " +
                       sizeText(r.width_px, r.height_px) + " differ in size"};
  if (l.width_px < 2 || l.height_px < 2)
    return core::Error{"camera calibration '" + calibration.origin + "': eye image " +
                       sizeText(l.width_px, l.height_px) + " is too small"};
  if (!(view.edge_fade_px >= 0)) return core::Error{"edge fade must be >= 0 camera pixels"};
  DistortionSetup s;
  s.display_w_px = profile.h_resolution_px;
  s.display_h_px = profile.v_resolution_px;
  s.frame_w_px = 2 * l.width_px;
  s.frame_h_px = l.height_px;
  s.edge_fade_px = view.edge_fade_px;
  for (int e = 0; e < 2; ++e) {
    auto& m = s.eyes[static_cast<std::size_t>(e)];
    const auto& cam = e == 0 ? calibration.left : calibration.right;
    m.lens = eyeLens(profile, static_cast<Eye>(e));
    m.camera = cam.intrinsics;
    m.camera_x0_px = e == 0 ? 0 : l.width_px;
  }
  updateViewRotation(s, calibration, view);
  return s;
}

void updateViewRotation(DistortionSetup& setup, const core::StereoCalibration& calibration,
                        const ViewOptions& view) {
  for (std::size_t e = 0; e < 2; ++e) {
    const auto& cam = e == 0 ? calibration.left : calibration.right;
    setup.eyes[e].R_cam_eye = composeEyeRotation(cam, view.delta_R[e], view.alignment_deg[e]);
  }
}

std::optional<CameraSample> mapDisplayPixel(const DistortionSetup& setup, const Eigen::Vector2d& px,
                                            int channel) {
  // 1. Which eye, and the pixel in that eye's viewport.
  const int eye = px.x() >= setup.eyes[1].lens.viewport_x0_px ? 1 : 0;
  const EyeMapping& m = setup.eyes[static_cast<std::size_t>(eye)];
  const Eigen::Vector2d pixel(px.x() - m.lens.viewport_x0_px, px.y());
  // 2. Lens: a viewing ray in the eye frame.
  const Eigen::Vector2d tangent = lensRay(m.lens, pixel, channel);
  // 3. Reprojection, alignment and rectification in one rotation.
  const Eigen::Vector3d ray_cam = m.R_cam_eye * Eigen::Vector3d(tangent.x(), tangent.y(), 1.0);
  // 4. Camera model.
  const auto cam_px = core::projectRay(m.camera, ray_cam);
  if (!cam_px) return std::nullopt;
  // 5. Inside the eye's image (all four bilinear neighbours exist), faded near the edge.
  const double u = cam_px->x(), v = cam_px->y();
  const double w = m.camera.width_px - 1, h = m.camera.height_px - 1;
  if (!(u >= 0 && u <= w && v >= 0 && v <= h)) return std::nullopt;
  const double edge_px = std::min(std::min(u, w - u), std::min(v, h - v));
  const double weight =
      setup.edge_fade_px > 0 ? std::clamp(edge_px / setup.edge_fade_px, 0.0, 1.0) : 1.0;
  return CameraSample{{u + m.camera_x0_px, v}, weight};
}

core::Status renderReference(const DistortionSetup& setup, const core::StereoFrame& frame,
                             RgbImage& out) {
  if (frame.width_px != setup.frame_w_px || frame.height_px != setup.frame_h_px)
    return core::Error{"frame " + sizeText(frame.width_px, frame.height_px) +
                       " does not match the camera model's side-by-side " +
                       sizeText(setup.frame_w_px, setup.frame_h_px)};
  if (frame.pixels.size() != frame.sizeBytes())
    return core::Error{"frame buffer holds " + std::to_string(frame.pixels.size()) +
                       " bytes, its geometry needs " + std::to_string(frame.sizeBytes())};
  out.resize(setup.display_w_px, setup.display_h_px);
  for (int y = 0; y < setup.display_h_px; ++y) {
    for (int x = 0; x < setup.display_w_px; ++x) {
      std::uint8_t* o = out.at(x, y);
      for (int c = 0; c < 3; ++c) {
        const auto s = mapDisplayPixel(setup, Eigen::Vector2d(x, y), c);
        if (!s) {
          o[c] = 0;
          continue;
        }
        // Bilinear, OpenCV convention; the last column/row needs no right/lower neighbour.
        const double fx = s->frame_px.x(), fy = s->frame_px.y();
        const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
        const int x1 = std::min(x0 + 1, frame.width_px - 1);
        const int y1 = std::min(y0 + 1, frame.height_px - 1);
        const double ax = fx - x0, ay = fy - y0;
        double p00[3], p10[3], p01[3], p11[3];
        framePixelRgb(frame, x0, y0, p00);
        framePixelRgb(frame, x1, y0, p10);
        framePixelRgb(frame, x0, y1, p01);
        framePixelRgb(frame, x1, y1, p11);
        const double top = p00[c] + ax * (p10[c] - p00[c]);
        const double bottom = p01[c] + ax * (p11[c] - p01[c]);
        const double value = s->weight * (top + ay * (bottom - top));
        o[c] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  }
  return {};
}

void buildRemapTables(const DistortionSetup& setup, int channel, std::vector<float>& map_x,
                      std::vector<float>& map_y) {
  const std::size_t n =
      static_cast<std::size_t>(setup.display_w_px) * static_cast<std::size_t>(setup.display_h_px);
  map_x.assign(n, -1.0f);
  map_y.assign(n, -1.0f);
  for (int y = 0; y < setup.display_h_px; ++y) {
    for (int x = 0; x < setup.display_w_px; ++x) {
      const auto s = mapDisplayPixel(setup, Eigen::Vector2d(x, y), channel);
      if (!s) continue;  // -1: outside, cv::remap's constant border gives black
      const std::size_t i =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(setup.display_w_px) +
          static_cast<std::size_t>(x);
      map_x[i] = static_cast<float>(s->frame_px.x());
      map_y[i] = static_cast<float>(s->frame_px.y());
    }
  }
}

void buildLensTangentTable(const DistortionSetup& setup, std::vector<float>& tangent_xy) {
  tangent_xy.resize(2 * static_cast<std::size_t>(setup.display_w_px) *
                    static_cast<std::size_t>(setup.display_h_px));
  std::array<EyeLens, 2> unit_lens{setup.eyes[0].lens, setup.eyes[1].lens};
  for (EyeLens& l : unit_lens) l.aberration = {1, 1, 1};
  std::size_t i = 0;
  for (int y = 0; y < setup.display_h_px; ++y) {
    for (int x = 0; x < setup.display_w_px; ++x, i += 2) {
      // The eye and its viewport pixel exactly as mapDisplayPixel() picks them.
      const int eye = x >= setup.eyes[1].lens.viewport_x0_px ? 1 : 0;
      const EyeLens& lens = unit_lens[static_cast<std::size_t>(eye)];
      const Eigen::Vector2d t = lensRay(lens, Eigen::Vector2d(x - lens.viewport_x0_px, y), 1);
      tangent_xy[i] = static_cast<float>(t.x());
      tangent_xy[i + 1] = static_cast<float>(t.y());
    }
  }
}

void buildLensMesh(const DistortionSetup& setup, int eye, int cell_px, LensMesh& mesh) {
  // The eye's columns exactly as mapDisplayPixel() and the per-eye viewports split them.
  const int split_px = std::clamp(setup.eyes[1].lens.viewport_x0_px, 0, setup.display_w_px);
  mesh.viewport_x0_px = eye == 0 ? 0 : split_px;
  mesh.viewport_w_px = eye == 0 ? split_px : setup.display_w_px - split_px;
  mesh.viewport_h_px = setup.display_h_px;
  EyeLens lens = setup.eyes[static_cast<std::size_t>(eye)].lens;
  lens.aberration = {1, 1, 1};
  const int step = std::max(cell_px, 1);
  // Grid lines every `step` window pixels from the viewport's bottom-left corner, and its far
  // edges: cells stay aligned with the rasteriser's blocks.
  auto lines = [step](int size) {
    std::vector<int> at;
    for (int v = 0; v < size; v += step) at.push_back(v);
    at.push_back(size);
    return at;
  };
  const std::vector<int> xs = lines(mesh.viewport_w_px), ys = lines(mesh.viewport_h_px);
  mesh.vertices.clear();
  mesh.indices.clear();
  if (mesh.viewport_w_px <= 0 || mesh.viewport_h_px <= 0) return;
  mesh.vertices.reserve(xs.size() * ys.size());
  for (const int y : ys)
    for (const int x : xs) {
      // Window position (x, y up, pixel centres at +0.5) -> viewport pixel (y down, centres at
      // integers), where lensRay() takes it.
      const Eigen::Vector2d pixel(x - 0.5, setup.display_h_px - y - 0.5);
      const Eigen::Vector2d t = lensRay(lens, pixel, 1);
      mesh.vertices.push_back({static_cast<float>(x), static_cast<float>(y),
                               static_cast<float>(t.x()), static_cast<float>(t.y())});
    }
  const auto nx = static_cast<std::uint32_t>(xs.size());
  for (std::uint32_t j = 0; j + 1 < ys.size(); ++j)
    for (std::uint32_t i = 0; i + 1 < nx; ++i) {
      const std::uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      mesh.indices.insert(mesh.indices.end(), {a, b, d, a, d, c});
    }
}

namespace {

// Camera pixel of a display point of one eye (viewport pixels, y down), green channel.
std::optional<Eigen::Vector2d> eyeCameraPx(const EyeMapping& m, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d t = lensRay(m.lens, pixel, 1);
  return core::projectRay(m.camera, m.R_cam_eye * Eigen::Vector3d(t.x(), t.y(), 1.0));
}

// The largest gap between the exact mapping and its interpolation on cells of `cell_px`.
double meshInterpolationErrorPx(const DistortionSetup& setup, int cell_px) {
  double worst = 0;
  for (int e = 0; e < 2; ++e) {
    LensMesh mesh;
    buildLensMesh(setup, e, cell_px, mesh);
    const EyeMapping& m = setup.eyes[static_cast<std::size_t>(e)];
    // Window position (y up) -> viewport pixel (y down), as buildLensMesh().
    auto at = [&](double x, double y) {
      return eyeCameraPx(m, Eigen::Vector2d(x - 0.5, setup.display_h_px - y - 0.5));
    };
    const std::size_t n = mesh.indices.size();
    for (std::size_t i = 0; i + 5 < n; i += 6) {
      // Cell corners a (bottom-left), b, d (top-right), c; triangles a-b-d and a-d-c.
      const LensMeshVertex& a = mesh.vertices[mesh.indices[i]];
      const LensMeshVertex& d = mesh.vertices[mesh.indices[i + 2]];
      const auto pa = at(a.viewport_x_px, a.viewport_y_px);
      const auto pb = at(d.viewport_x_px, a.viewport_y_px);
      const auto pc = at(a.viewport_x_px, d.viewport_y_px);
      const auto pd = at(d.viewport_x_px, d.viewport_y_px);
      if (!pa || !pb || !pc || !pd) continue;  // no pixel there: drawn black either way
      const double mx = 0.5 * (a.viewport_x_px + d.viewport_x_px);
      const double my = 0.5 * (a.viewport_y_px + d.viewport_y_px);
      // Midpoints interpolate between the two ends of their edge (the centre: the diagonal's).
      const std::pair<Eigen::Vector2d, Eigen::Vector2d> probes[] = {
          {{mx, my}, 0.5 * (*pa + *pd)},
          {{mx, a.viewport_y_px}, 0.5 * (*pa + *pb)},
          {{mx, d.viewport_y_px}, 0.5 * (*pc + *pd)},
          {{a.viewport_x_px, my}, 0.5 * (*pa + *pc)},
          {{d.viewport_x_px, my}, 0.5 * (*pb + *pd)}};
      for (const auto& [point, interpolated] : probes)
        if (const auto exact = at(point.x(), point.y()))
          worst = std::max(worst, (*exact - interpolated).norm());
    }
  }
  return worst;
}

}  // namespace

int lensMeshCellPx(const DistortionSetup& setup, int max_cell_px, double tolerance_px) {
  for (int cell = std::max(max_cell_px, 2); cell >= 2; cell /= 2)
    if (meshInterpolationErrorPx(setup, cell) <= tolerance_px) return cell;
  return 1;
}

}  // namespace periscope::renderer
