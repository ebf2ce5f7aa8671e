// tests/openxr_fault_layer.cpp — an OpenXR API layer for tests that drives the session life-cycle
// a runtime without a headset never goes through: the headset falling asleep and waking up, the
// session lost (announced, or not), the runtime (instance) going away.
//
// It sits between the real loader and the real runtime (Monado): enabled with
// XR_API_LAYER_PATH=<folder of its manifest> XR_ENABLE_API_LAYERS=XR_APILAYER_PERISCOPE_fault.
// Everything it does not fake goes down to the runtime. Chosen by the environment:
//   PERISCOPE_XR_FAULT              sleep | loss_pending | session_lost | instance_lost
//   PERISCOPE_XR_FAULT_AFTER_FRAMES frames submitted (xrEndFrame success) before it (default 30)
//   PERISCOPE_XR_SLEEP_MS           how long the headset sleeps (default 1500)
//   PERISCOPE_XR_FAULT_LOG          a file it appends "<CLOCK_MONOTONIC ns> <what>" lines to
//   PERISCOPE_XR_FRAME_LOG          a file it writes one line per xrEndFrame to: what the runtime
//                                   was handed (below)
//   PERISCOPE_XR_FOCUS_FILE         while this file exists the session is not focused (below)
// The frame log, per submitted frame: "<ns> <layers> <quads> <turn_deg> <yaw_deg>", where layers
// is the layer count, quads how many of them are quad layers, and turn_deg / yaw_deg the angle
// (and its signed part about the view's up axis) from the left eye's pose xrLocateViews gave for
// that frame to the pose the projection layer's left view was submitted with: the rotation the
// runtime's own reprojection is asked to apply (0 when the layer names the located view).
// sleep: VISIBLE -> SYNCHRONIZED -> STOPPING as a runtime does when the headset's proximity
// sensor goes off; the application's xrEndSession takes it to IDLE (the runtime's session stays
// running underneath, not submitted to); after the sleep READY, and once the application has
// begun the session again, SYNCHRONIZED -> VISIBLE -> FOCUSED. loss_pending: the
// XrEventDataSessionStateChanged to LOSS_PENDING, then XR_ERROR_SESSION_LOST from session calls
// (the spec's order). session_lost: XR_ERROR_SESSION_LOST from xrWaitFrame with no warning (a
// runtime that crashed). instance_lost: XrEventDataInstanceLossPending, then
// XR_ERROR_INSTANCE_LOST.
// Focus (PERISCOPE_XR_FOCUS_FILE, with any fault or none): when the file appears the session
// goes FOCUSED -> VISIBLE (another application took the input, as a runtime's system menu does)
// and xrSyncActions returns XR_SESSION_NOT_FOCUSED; the action states are left as the runtime
// gives them (still active and pressed: harsher than the spec, which makes them inactive, so an
// application that trusts the states over the result is caught); when it goes, FOCUSED again.
#include <openxr/openxr.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <mutex>
#include <string>

namespace {

// The loader's layer interface (loader_interfaces.h of the OpenXR SDK; not in Debian's -dev
// package). Values and layouts are the loader ABI, version 1.
enum XrLoaderInterfaceStructs {
  XR_LOADER_INTERFACE_STRUCT_UNINTIALIZED = 0,
  XR_LOADER_INTERFACE_STRUCT_LOADER_INFO,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST,
  XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_CREATE_INFO,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_NEXT_INFO,
};
constexpr std::uint32_t kLayerInterfaceVersion = 1;
constexpr std::size_t kMaxLayerName = 256;
constexpr std::size_t kMaxSettingsPath = 512;
constexpr const char* kLayerName = "XR_APILAYER_PERISCOPE_fault";

struct XrApiLayerCreateInfo;
using PFN_xrCreateApiLayerInstance = XrResult(XRAPI_PTR*)(const XrInstanceCreateInfo*,
                                                          const XrApiLayerCreateInfo*, XrInstance*);
struct XrNegotiateLoaderInfo {
  XrLoaderInterfaceStructs structType;
  std::uint32_t structVersion;
  std::size_t structSize;
  std::uint32_t minInterfaceVersion;
  std::uint32_t maxInterfaceVersion;
  XrVersion minApiVersion;
  XrVersion maxApiVersion;
};
struct XrNegotiateApiLayerRequest {
  XrLoaderInterfaceStructs structType;
  std::uint32_t structVersion;
  std::size_t structSize;
  std::uint32_t layerInterfaceVersion;
  XrVersion layerApiVersion;
  PFN_xrGetInstanceProcAddr getInstanceProcAddr;
  PFN_xrCreateApiLayerInstance createApiLayerInstance;
};
struct XrApiLayerNextInfo {
  XrLoaderInterfaceStructs structType;
  std::uint32_t structVersion;
  std::size_t structSize;
  char layerName[kMaxLayerName];
  PFN_xrGetInstanceProcAddr nextGetInstanceProcAddr;
  PFN_xrCreateApiLayerInstance nextCreateApiLayerInstance;
  XrApiLayerNextInfo* next;
};
struct XrApiLayerCreateInfo {
  XrLoaderInterfaceStructs structType;
  std::uint32_t structVersion;
  std::size_t structSize;
  void* loaderInstance;
  char settings_file_location[kMaxSettingsPath];
  XrApiLayerNextInfo* nextInfo;
};

enum class Fault { kNone, kSleep, kLossPending, kSessionLost, kInstanceLost };
enum class Stage { kNormal, kAsleep, kWaking, kLost, kInstanceGone };

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

long envNumber(const char* name, long fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : fallback;
}

struct State {
  std::mutex mutex;  // the pose thread locates spaces while the render thread polls and submits
  PFN_xrGetInstanceProcAddr next_gipa = nullptr;
  PFN_xrPollEvent poll_event = nullptr;
  PFN_xrWaitFrame wait_frame = nullptr;
  PFN_xrBeginFrame begin_frame = nullptr;
  PFN_xrEndFrame end_frame = nullptr;
  PFN_xrLocateViews locate_views = nullptr;
  PFN_xrLocateSpace locate_space = nullptr;
  PFN_xrBeginSession begin_session = nullptr;
  PFN_xrEndSession end_session = nullptr;
  PFN_xrRequestExitSession request_exit = nullptr;
  PFN_xrCreateSession create_session = nullptr;
  PFN_xrSyncActions sync_actions = nullptr;
  std::string focus_file;
  bool unfocused = false;
  Fault fault = Fault::kNone;
  long after_frames = 30;
  long sleep_ms = 1500;
  std::string log_file;
  FILE* frame_log = nullptr;
  XrQuaternionf located_left{0, 0, 0, 1};
  XrSession session = XR_NULL_HANDLE;
  Stage stage = Stage::kNormal;
  long frames = 0;
  bool fired = false;
  std::int64_t asleep_since_ns = 0;
  bool woke_session_begun = false;
  XrTime last_display_time = 0;
  std::deque<XrEventDataBuffer> events;
  bool instance_event_delivered = false;

  void log(const char* what) {
    if (log_file.empty()) return;
    if (FILE* f = std::fopen(log_file.c_str(), "a")) {
      std::fprintf(f, "%lld %s\n", static_cast<long long>(monotonicNs()), what);
      std::fclose(f);
    }
  }
  void queueState(XrSessionState s) {
    XrEventDataBuffer b{};
    auto* e = reinterpret_cast<XrEventDataSessionStateChanged*>(&b);
    e->type = XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED;
    e->session = session;
    e->state = s;
    e->time = last_display_time;
    events.push_back(b);
  }
  // The focus file appeared or went: the state change it stands for.
  void checkFocusFile() {
    if (focus_file.empty() || stage != Stage::kNormal) return;
    const bool lost = ::access(focus_file.c_str(), F_OK) == 0;
    if (lost == unfocused) return;
    unfocused = lost;
    queueState(lost ? XR_SESSION_STATE_VISIBLE : XR_SESSION_STATE_FOCUSED);
    log(lost ? "unfocused" : "focused");
  }
  // What a session call returns instead of going down, or XR_SUCCESS to forward it.
  XrResult sessionFault() const {
    if (stage == Stage::kLost) return XR_ERROR_SESSION_LOST;
    if (stage == Stage::kInstanceGone) return XR_ERROR_INSTANCE_LOST;
    return XR_SUCCESS;
  }
  void onFrameSubmitted() {
    ++frames;
    if (fired || fault == Fault::kNone || frames < after_frames) {
      if (stage == Stage::kWaking && woke_session_begun) {
        // The runtime shows the application again once it submits.
        queueState(XR_SESSION_STATE_SYNCHRONIZED);
        queueState(XR_SESSION_STATE_VISIBLE);
        queueState(XR_SESSION_STATE_FOCUSED);
        stage = Stage::kNormal;
        log("awake");
      }
      return;
    }
    fired = true;
    switch (fault) {
      case Fault::kSleep:
        queueState(XR_SESSION_STATE_VISIBLE);
        queueState(XR_SESSION_STATE_SYNCHRONIZED);
        queueState(XR_SESSION_STATE_STOPPING);
        stage = Stage::kAsleep;
        log("asleep");
        break;
      case Fault::kLossPending:
        queueState(XR_SESSION_STATE_LOSS_PENDING);
        stage = Stage::kLost;
        log("loss_pending");
        break;
      case Fault::kSessionLost:
        stage = Stage::kLost;
        log("session_lost");
        break;
      case Fault::kInstanceLost: {
        XrEventDataBuffer b{};
        auto* e = reinterpret_cast<XrEventDataInstanceLossPending*>(&b);
        e->type = XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING;
        e->lossTime = last_display_time;
        events.push_back(b);
        stage = Stage::kInstanceGone;
        log("instance_lost");
        break;
      }
      case Fault::kNone:
        break;
    }
  }
};

State& state() {
  static State s;
  return s;
}

// The turn from the located left eye a to the submitted left view b: b = a * d; d's angle, and
// its signed component about the eye's y (up) axis (positive: turned left).
void logFrame(State& s, const XrFrameEndInfo& info) {
  int quads = 0;
  double turn_deg = 0, yaw_deg = 0;
  for (std::uint32_t i = 0; i < info.layerCount; ++i) {
    const XrCompositionLayerBaseHeader* l = info.layers[i];
    if (l->type == XR_TYPE_COMPOSITION_LAYER_QUAD) ++quads;
    if (l->type != XR_TYPE_COMPOSITION_LAYER_PROJECTION) continue;
    const auto* p = reinterpret_cast<const XrCompositionLayerProjection*>(l);
    if (p->viewCount < 1) continue;
    const XrQuaternionf a = s.located_left, b = p->views[0].pose.orientation;
    // d = conj(a) * b
    const double aw = a.w, ax = -a.x, ay = -a.y, az = -a.z;
    const double dw = aw * b.w - ax * b.x - ay * b.y - az * b.z;
    const double dx = aw * b.x + ax * b.w + ay * b.z - az * b.y;
    const double dy = aw * b.y - ax * b.z + ay * b.w + az * b.x;
    const double dz = aw * b.z + ax * b.y - ay * b.x + az * b.w;
    const double v = std::sqrt(dx * dx + dy * dy + dz * dz);
    turn_deg = 2 * std::atan2(v, std::fabs(dw)) * 180 / M_PI;
    yaw_deg = 2 * std::atan2(dw < 0 ? -dy : dy, std::fabs(dw)) * 180 / M_PI;
  }
  std::fprintf(s.frame_log, "%lld %u %d %.4f %.4f\n", static_cast<long long>(monotonicNs()),
               info.layerCount, quads, turn_deg, yaw_deg);
  std::fflush(s.frame_log);
}

XRAPI_ATTR XrResult XRAPI_CALL faultPollEvent(XrInstance instance, XrEventDataBuffer* out) {
  State& s = state();
  std::unique_lock lock(s.mutex);
  s.checkFocusFile();
  if (!s.events.empty()) {
    const void* next = out->next;
    *out = s.events.front();
    out->next = next;
    s.events.pop_front();
    if (out->type == XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING) s.instance_event_delivered = true;
    return XR_SUCCESS;
  }
  if (s.stage == Stage::kInstanceGone && s.instance_event_delivered) return XR_ERROR_INSTANCE_LOST;
  if (s.stage == Stage::kAsleep && s.asleep_since_ns != 0 &&
      monotonicNs() - s.asleep_since_ns >= s.sleep_ms * 1000000LL) {
    s.stage = Stage::kWaking;
    s.woke_session_begun = false;
    s.queueState(XR_SESSION_STATE_READY);
    s.log("ready");
  }
  if (!s.events.empty()) {
    lock.unlock();
    return faultPollEvent(instance, out);
  }
  if (s.stage == Stage::kLost) return XR_EVENT_UNAVAILABLE;  // nothing more from a lost session
  lock.unlock();
  return s.poll_event(instance, out);
}

XRAPI_ATTR XrResult XRAPI_CALL faultWaitFrame(XrSession session, const XrFrameWaitInfo* info,
                                              XrFrameState* out) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
  }
  const XrResult r = s.wait_frame(session, info, out);
  if (XR_SUCCEEDED(r)) {
    std::lock_guard lock(s.mutex);
    s.last_display_time = out->predictedDisplayTime;
  }
  return r;
}

XRAPI_ATTR XrResult XRAPI_CALL faultBeginFrame(XrSession session, const XrFrameBeginInfo* info) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
  }
  return s.begin_frame(session, info);
}

XRAPI_ATTR XrResult XRAPI_CALL faultEndFrame(XrSession session, const XrFrameEndInfo* info) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
  }
  const XrResult r = s.end_frame(session, info);
  if (XR_SUCCEEDED(r)) {
    std::lock_guard lock(s.mutex);
    s.onFrameSubmitted();
    if (s.frame_log) logFrame(s, *info);
  }
  return r;
}

XRAPI_ATTR XrResult XRAPI_CALL faultLocateViews(XrSession session, const XrViewLocateInfo* info,
                                                XrViewState* state_out, std::uint32_t capacity,
                                                std::uint32_t* count, XrView* views) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
  }
  const XrResult r = s.locate_views(session, info, state_out, capacity, count, views);
  if (XR_SUCCEEDED(r) && views && capacity > 0 && *count > 0) {
    std::lock_guard lock(s.mutex);
    s.located_left = views[0].pose.orientation;
  }
  return r;
}

XRAPI_ATTR XrResult XRAPI_CALL faultLocateSpace(XrSpace space, XrSpace base, XrTime time,
                                                XrSpaceLocation* out) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
  }
  return s.locate_space(space, base, time, out);
}

XRAPI_ATTR XrResult XRAPI_CALL faultSyncActions(XrSession session, const XrActionsSyncInfo* info) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
  }
  const XrResult r = s.sync_actions(session, info);
  std::lock_guard lock(s.mutex);
  return r == XR_SUCCESS && s.unfocused ? XR_SESSION_NOT_FOCUSED : r;
}

XRAPI_ATTR XrResult XRAPI_CALL faultBeginSession(XrSession session,
                                                 const XrSessionBeginInfo* info) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
    if (s.stage == Stage::kWaking) {
      // The runtime's own session never stopped: begun again only on this side.
      s.woke_session_begun = true;
      s.log("begun_again");
      return XR_SUCCESS;
    }
  }
  return s.begin_session(session, info);
}

XRAPI_ATTR XrResult XRAPI_CALL faultEndSession(XrSession session) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
    if (s.stage == Stage::kAsleep) {
      if (s.asleep_since_ns != 0) return XR_ERROR_SESSION_NOT_RUNNING;
      s.asleep_since_ns = monotonicNs();
      s.queueState(XR_SESSION_STATE_IDLE);
      s.log("ended");
      return XR_SUCCESS;
    }
  }
  return s.end_session(session);
}

XRAPI_ATTR XrResult XRAPI_CALL faultRequestExitSession(XrSession session) {
  State& s = state();
  {
    std::lock_guard lock(s.mutex);
    if (XrResult r = s.sessionFault(); r != XR_SUCCESS) return r;
    if (s.stage == Stage::kAsleep || s.stage == Stage::kWaking) return XR_ERROR_SESSION_NOT_RUNNING;
  }
  return s.request_exit(session);
}

XRAPI_ATTR XrResult XRAPI_CALL faultCreateSession(XrInstance instance,
                                                  const XrSessionCreateInfo* info,
                                                  XrSession* session) {
  State& s = state();
  const XrResult r = s.create_session(instance, info, session);
  if (XR_SUCCEEDED(r)) {
    std::lock_guard lock(s.mutex);
    s.session = *session;
  }
  return r;
}

XRAPI_ATTR XrResult XRAPI_CALL faultGetInstanceProcAddr(XrInstance instance, const char* name,
                                                        PFN_xrVoidFunction* function) {
  State& s = state();
  if (!s.next_gipa) return XR_ERROR_HANDLE_INVALID;  // before the instance exists
  const XrResult r = s.next_gipa(instance, name, function);
  if (XR_FAILED(r) || !name) return r;
  struct Hook {
    const char* name;
    PFN_xrVoidFunction fn;
  };
  const Hook hooks[] = {
      {"xrPollEvent", reinterpret_cast<PFN_xrVoidFunction>(faultPollEvent)},
      {"xrWaitFrame", reinterpret_cast<PFN_xrVoidFunction>(faultWaitFrame)},
      {"xrBeginFrame", reinterpret_cast<PFN_xrVoidFunction>(faultBeginFrame)},
      {"xrEndFrame", reinterpret_cast<PFN_xrVoidFunction>(faultEndFrame)},
      {"xrLocateViews", reinterpret_cast<PFN_xrVoidFunction>(faultLocateViews)},
      {"xrLocateSpace", reinterpret_cast<PFN_xrVoidFunction>(faultLocateSpace)},
      {"xrBeginSession", reinterpret_cast<PFN_xrVoidFunction>(faultBeginSession)},
      {"xrEndSession", reinterpret_cast<PFN_xrVoidFunction>(faultEndSession)},
      {"xrRequestExitSession", reinterpret_cast<PFN_xrVoidFunction>(faultRequestExitSession)},
      {"xrCreateSession", reinterpret_cast<PFN_xrVoidFunction>(faultCreateSession)},
      {"xrSyncActions", reinterpret_cast<PFN_xrVoidFunction>(faultSyncActions)},
      {"xrGetInstanceProcAddr", reinterpret_cast<PFN_xrVoidFunction>(faultGetInstanceProcAddr)},
  };
  for (const Hook& h : hooks) {
    if (std::strcmp(name, h.name) == 0) {
      *function = h.fn;
      break;
    }
  }
  return r;
}

template <class F>
void resolve(XrInstance instance, const char* name, F& fn) {
  PFN_xrVoidFunction f = nullptr;
  state().next_gipa(instance, name, &f);
  fn = reinterpret_cast<F>(f);
}

XRAPI_ATTR XrResult XRAPI_CALL faultCreateApiLayerInstance(const XrInstanceCreateInfo* info,
                                                           const XrApiLayerCreateInfo* layer_info,
                                                           XrInstance* instance) {
  if (!layer_info || !layer_info->nextInfo) return XR_ERROR_INITIALIZATION_FAILED;
  State& s = state();
  {
    // A new instance starts the script afresh (the loader keeps the library loaded).
    std::lock_guard lock(s.mutex);
    if (s.frame_log) std::fclose(s.frame_log);
    s.frame_log = nullptr;
    s.session = XR_NULL_HANDLE;
    s.stage = Stage::kNormal;
    s.frames = 0;
    s.fired = false;
    s.asleep_since_ns = 0;
    s.woke_session_begun = false;
    s.events.clear();
    s.instance_event_delivered = false;
    s.unfocused = false;
  }
  s.next_gipa = layer_info->nextInfo->nextGetInstanceProcAddr;
  XrApiLayerCreateInfo down = *layer_info;
  down.nextInfo = layer_info->nextInfo->next;
  const XrResult r = layer_info->nextInfo->nextCreateApiLayerInstance(info, &down, instance);
  if (XR_FAILED(r)) return r;
  resolve(*instance, "xrPollEvent", s.poll_event);
  resolve(*instance, "xrWaitFrame", s.wait_frame);
  resolve(*instance, "xrBeginFrame", s.begin_frame);
  resolve(*instance, "xrEndFrame", s.end_frame);
  resolve(*instance, "xrLocateViews", s.locate_views);
  resolve(*instance, "xrLocateSpace", s.locate_space);
  resolve(*instance, "xrBeginSession", s.begin_session);
  resolve(*instance, "xrEndSession", s.end_session);
  resolve(*instance, "xrRequestExitSession", s.request_exit);
  resolve(*instance, "xrCreateSession", s.create_session);
  resolve(*instance, "xrSyncActions", s.sync_actions);
  const char* focus = std::getenv("PERISCOPE_XR_FOCUS_FILE");
  s.focus_file = focus ? focus : "";
  const std::string fault =
      std::getenv("PERISCOPE_XR_FAULT") ? std::getenv("PERISCOPE_XR_FAULT") : "";
  s.fault = fault == "sleep"           ? Fault::kSleep
            : fault == "loss_pending"  ? Fault::kLossPending
            : fault == "session_lost"  ? Fault::kSessionLost
            : fault == "instance_lost" ? Fault::kInstanceLost
                                       : Fault::kNone;
  s.after_frames = envNumber("PERISCOPE_XR_FAULT_AFTER_FRAMES", 30);
  s.sleep_ms = envNumber("PERISCOPE_XR_SLEEP_MS", 1500);
  if (const char* f = std::getenv("PERISCOPE_XR_FAULT_LOG")) s.log_file = f;
  if (const char* f = std::getenv("PERISCOPE_XR_FRAME_LOG"); f && *f && !s.frame_log)
    s.frame_log = std::fopen(f, "w");
  s.log(("layer " + fault).c_str());
  return r;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) XrResult XRAPI_CALL
xrNegotiateLoaderApiLayerInterface(const XrNegotiateLoaderInfo* loader_info, const char* layer_name,
                                   XrNegotiateApiLayerRequest* request) {
  if (!loader_info || !request || (layer_name && std::strcmp(layer_name, kLayerName) != 0))
    return XR_ERROR_INITIALIZATION_FAILED;
  if (loader_info->structType != XR_LOADER_INTERFACE_STRUCT_LOADER_INFO ||
      request->structType != XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST ||
      loader_info->minInterfaceVersion > kLayerInterfaceVersion ||
      loader_info->maxInterfaceVersion < kLayerInterfaceVersion)
    return XR_ERROR_INITIALIZATION_FAILED;
  request->layerInterfaceVersion = kLayerInterfaceVersion;
  request->layerApiVersion = XR_CURRENT_API_VERSION;
  request->getInstanceProcAddr = faultGetInstanceProcAddr;
  request->createApiLayerInstance = faultCreateApiLayerInstance;
  return XR_SUCCESS;
}
