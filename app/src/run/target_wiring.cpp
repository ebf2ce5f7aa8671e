// app/src/run/target_wiring.cpp — a surface or an OpenXR session for the display loop.
#include "app/src/run/target_wiring.h"

#include <utility>

#include "tracking/head_locator.h"
#ifdef PERISCOPE_WITH_OPENXR
#include "renderer/xr_display.h"
#include "renderer/xr_target.h"
#endif

namespace periscope::app::run {

// A head locator attached to the run's slot while the target lives; detached (waiting for a
// locate in progress) before it goes.
class HeadAttachment {
 public:
  HeadAttachment(std::shared_ptr<tracking::HeadLocatorSlot> slot,
                 std::unique_ptr<tracking::HeadLocator> locator)
      : slot_(std::move(slot)), locator_(std::move(locator)) {
    if (slot_) slot_->attach(locator_.get());
  }
  ~HeadAttachment() {
    if (slot_) slot_->detach();
  }
  HeadAttachment(const HeadAttachment&) = delete;
  HeadAttachment& operator=(const HeadAttachment&) = delete;

 private:
  std::shared_ptr<tracking::HeadLocatorSlot> slot_;
  std::unique_ptr<tracking::HeadLocator> locator_;
};

WiredTarget::WiredTarget() = default;
WiredTarget::WiredTarget(WiredTarget&&) noexcept = default;
WiredTarget::~WiredTarget() {
  head.reset();  // before the target whose head it locates
}

namespace {

renderer::SurfaceTargetOptions surfaceOptions(const RenderLoopParts& p) {
  renderer::SurfaceTargetOptions o;
  o.display = p.config.display;
  o.hmd = p.config.hmd;
  o.renderer = p.config.renderer;
  o.hud = p.config.run.hud;
  o.display_latency_ns = core::msToNs(p.config.run.display_latency_ms);
  o.tuning_file = p.tuning_file;
  return o;
}

#ifdef PERISCOPE_WITH_OPENXR
// The display's head for the "openxr" pose source (robotlink cannot see the renderer).
class XrHeadLocator final : public tracking::HeadLocator {
 public:
  explicit XrHeadLocator(const renderer::XrDisplay& display) : display_(display) {}
  std::optional<core::Pose> locateHead(core::TimestampNs t_ns) const override {
    return display_.locateHead(t_ns);
  }

 private:
  const renderer::XrDisplay& display_;
};

teleop::ControllerEnable controllerEnable(renderer::XrHandEnable h) {
  switch (h) {
    case renderer::XrHandEnable::kPressed:
      return teleop::ControllerEnable::kPressed;
    case renderer::XrHandEnable::kReleased:
      return teleop::ControllerEnable::kReleased;
    case renderer::XrHandEnable::kUnavailable:
      break;
  }
  return teleop::ControllerEnable::kUnavailable;
}

// "controller enable: bound to left valve/index_controller, ..." (or why it is not).
std::string controllerEnableText(const renderer::XrDisplay& xr) {
  const std::string binding = xr.enableBinding();
  if (!xr.hasEnableAction()) return "controller enable " + binding;
  return binding.empty() ? "controller enable: no controller bound"
                         : "controller enable: bound to " + binding;
}

void wireOpenXr(WiredTarget& w, const RenderLoopParts& p) {
  renderer::XrDisplay& xr = *w.target->xrDisplay();
  w.head = std::make_unique<HeadAttachment>(p.openxr_head, std::make_unique<XrHeadLocator>(xr));
  w.head_from_target = p.config.pose.source == tracking::PoseSourceKind::kOpenXr;
  w.controller_text = [&xr] { return controllerEnableText(xr); };
  // Without an action set the display warned why; the enable thread then reads no controller.
  if (!xr.hasEnableAction()) return;
  w.read_controller = [&xr] {
    const renderer::XrEnableReading r = xr.readEnable();
    teleop::ControllerReading out{};
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = controllerEnable(r.hands[i]);
    return out;
  };
}

core::Result<WiredTarget> openXr(const RenderLoopParts& p, const RunHooks& hooks) {
  renderer::XrTargetOptions o;
  o.display = p.config.display;
  o.renderer = p.config.renderer;
  o.hud = p.config.run.hud;
  o.on_hud_readback = hooks.on_hud_readback;
  auto target = renderer::openXrTarget(o, p.calibration);
  if (!target) return target.error();
  WiredTarget w;
  w.target = std::move(*target);
  wireOpenXr(w, p);
  return w;
}
#endif

}  // namespace

core::Result<WiredTarget> openDisplayTarget(const RenderLoopParts& p, const RunHooks& hooks) {
  if (p.config.display.mode == renderer::DisplayMode::kOpenXr) {
#ifdef PERISCOPE_WITH_OPENXR
    return openXr(p, hooks);
#else
    (void)hooks;
    return core::Error{
        "display.mode = \"openxr\": this build has no OpenXR (configure with "
        "-DPERISCOPE_WITH_OPENXR=ON and libopenxr-dev installed)"};
#endif
  }
  auto target = renderer::openSurfaceTarget(surfaceOptions(p), p.calibration);
  if (!target) return target.error();
  WiredTarget w;
  w.target = std::move(*target);
  return w;
}

}  // namespace periscope::app::run
