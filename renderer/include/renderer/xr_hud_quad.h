// renderer/xr_hud_quad.h — where the HUD panel sits in the headset: a quad layer fixed to
// the head (VIEW space), below the line of sight, tilted to face the eyes.
#pragma once

#include "core/pose.h"

namespace periscope::renderer {

struct XrHudQuad {
  core::Pose pose_in_view;  // the quad's centre and orientation in the VIEW space (mm)
  double width_m = 0, height_m = 0;
};

// A panel `width_deg` x `height_deg` as seen from the eyes, its centre `down_deg` below straight
// ahead, `distance_m` away along that line. The quad faces the eyes (its normal points at them).
XrHudQuad hudQuadPlacement(double width_deg, double height_deg, double down_deg, double distance_m);

// The headset's default: 32 x 16 deg, 12 deg down, 1 m, with a panel image of 640 x 320 px
// (20 px/deg, about a current headset's own resolution, so the runtime does not blur the text).
XrHudQuad defaultHudQuad();
constexpr int kHudPanelWidthPx = 640;
constexpr int kHudPanelHeightPx = 320;
constexpr double kHudPanelHeightDeg = 16;

}  // namespace periscope::renderer
