// tracking/openhmd/openhmd_pose_source.cpp — a headset's pose through OpenHMD.
//
// OpenHMD's fusion runs inside ohmd_ctx_update(), called from latest() on the reader's thread;
// the sample is stamped with core::Clock right after the update (OpenHMD gives no timestamp).
// OpenHMD's frame is the HMD frame of docs/frames.md (x right, y up, z back), metres.
#include <openhmd.h>

#include "core/clock.h"
#include "tracking/pose_source.h"

namespace periscope::tracking {
namespace {

struct ContextDeleter {
  void operator()(ohmd_context* c) const { ohmd_ctx_destroy(c); }  // also closes devices
};
using ContextPtr = std::unique_ptr<ohmd_context, ContextDeleter>;

const char* deviceClassName(int device_class) {
  switch (device_class) {
    case OHMD_DEVICE_CLASS_HMD:
      return "HMD";
    case OHMD_DEVICE_CLASS_CONTROLLER:
      return "controller";
    case OHMD_DEVICE_CLASS_GENERIC_TRACKER:
      return "tracker";
    default:
      return "unknown class";
  }
}

class OpenHmdPoseSource final : public PoseSource {
 public:
  OpenHmdPoseSource(ContextPtr ctx, ohmd_device* device, std::string product)
      : ctx_(std::move(ctx)), device_(device), product_(std::move(product)) {}

  std::optional<core::Pose> latest() override {
    ohmd_ctx_update(ctx_.get());
    const core::TimestampNs now = core::Clock::nowNs();
    float q[4] = {0, 0, 0, 1};
    float p[3] = {0, 0, 0};
    if (ohmd_device_getf(device_, OHMD_ROTATION_QUAT, q) != OHMD_S_OK) return last_;
    ohmd_device_getf(device_, OHMD_POSITION_VECTOR, p);  // zero where not tracked
    auto quat = core::normalizedQuaternion(Eigen::Quaterniond(q[3], q[0], q[1], q[2]));
    if (!quat) return last_;  // a device that has not produced a reading yet
    core::Pose pose;
    pose.orientation = *quat;
    pose.position_mm = Eigen::Vector3d(p[0], p[1], p[2]) * 1000.0;
    pose.time_ns = now;
    last_ = pose;
    return last_;
  }

  std::string describe() const override { return "openhmd: " + product_; }

 private:
  ContextPtr ctx_;
  ohmd_device* device_;  // owned by ctx_
  std::string product_;
  std::optional<core::Pose> last_;
};

}  // namespace

core::Result<std::unique_ptr<PoseSource>> openOpenHmdPoseSource(int index,
                                                                const std::string& name) {
  ContextPtr ctx(ohmd_ctx_create());
  if (!ctx) return core::Error{"openhmd: ohmd_ctx_create failed"};
  const int count = ohmd_ctx_probe(ctx.get());
  if (count < 0) {
    return core::Error{std::string("openhmd: probe failed: ") + ohmd_ctx_get_error(ctx.get())};
  }
  std::string products;
  int chosen = -1;
  int first_headset = -1;
  for (int i = 0; i < count; ++i) {
    const std::string product = ohmd_list_gets(ctx.get(), i, OHMD_PRODUCT);
    int device_class = -1, flags = 0;
    ohmd_list_geti(ctx.get(), i, OHMD_DEVICE_CLASS, &device_class);
    ohmd_list_geti(ctx.get(), i, OHMD_DEVICE_FLAGS, &flags);
    const bool is_null = (flags & OHMD_DEVICE_FLAGS_NULL_DEVICE) != 0;
    // OpenHMD always lists its built-in "External Device" (a tracker fed by the application)
    // and "HMD Null Device" (a dummy headset): both stream identity poses, never a head.
    const bool is_external = product.find("External") != std::string::npos;
    products += (i ? ", " : "") + std::to_string(i) + ": " + product + " (" +
                deviceClassName(device_class) + (is_null ? ", null" : "") + ")";
    if (first_headset < 0 && device_class == OHMD_DEVICE_CLASS_HMD && !is_null && !is_external)
      first_headset = i;
    if (chosen < 0 && !name.empty() && product.find(name) != std::string::npos) chosen = i;
  }
  if (name.empty()) chosen = index < 0 ? first_headset : (index < count ? index : -1);
  if (chosen < 0) {
    const std::string found = " among " + std::to_string(count) + " found (" +
                              (products.empty() ? "none" : products) + ")";
    if (name.empty() && index < 0) {
      return core::Error{"openhmd: no headset (an HMD that is not a Null or External device)" +
                         found + "; is it plugged in, and readable (udev rules)?"};
    }
    const std::string want = name.empty() ? "index " + std::to_string(index) : "'" + name + "'";
    return core::Error{"openhmd: no device " + want + found};
  }
  ohmd_device* device = ohmd_list_open_device(ctx.get(), chosen);
  if (!device) {
    return core::Error{"openhmd: cannot open device " + std::to_string(chosen) + ": " +
                       ohmd_ctx_get_error(ctx.get())};
  }
  std::string product = ohmd_list_gets(ctx.get(), chosen, OHMD_PRODUCT);
  return std::unique_ptr<PoseSource>(
      std::make_unique<OpenHmdPoseSource>(std::move(ctx), device, std::move(product)));
}

}  // namespace periscope::tracking
