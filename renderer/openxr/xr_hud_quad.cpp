// renderer/openxr/xr_hud_quad.cpp — the HUD quad's pose and size in the VIEW space.
#include "renderer/xr_hud_quad.h"

#include <cmath>

namespace periscope::renderer {

XrHudQuad hudQuadPlacement(double width_deg, double height_deg, double down_deg,
                           double distance_m) {
  XrHudQuad q;
  const double down = core::degToRad(down_deg);
  // VIEW space axes: x right, y up, z back; straight ahead is -z.
  q.pose_in_view.position_mm =
      1000.0 * distance_m * Eigen::Vector3d(0, -std::sin(down), -std::cos(down));
  // A quad's normal is +z; turned about x by -down it points back up the line of sight.
  q.pose_in_view.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(-down, Eigen::Vector3d::UnitX()));
  q.width_m = 2 * distance_m * std::tan(core::degToRad(width_deg) / 2);
  q.height_m = 2 * distance_m * std::tan(core::degToRad(height_deg) / 2);
  return q;
}

XrHudQuad defaultHudQuad() {
  return hudQuadPlacement(32, kHudPanelHeightDeg, 12, 1.0);
}

}  // namespace periscope::renderer
