// tests/network_test_support.h — the small stream both network video test programs send and
// read: a synthetic pattern with its frame code, a sender pacing it, waiting helpers, and the
// one watch of an impaired stream (gaps, capture order, frame codes read back) both judge by.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>

#include "capture/frame_code.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/clock.h"
#include "core/frame_mailbox.h"
#include "core/stereo_frame.h"
#include "network/network_source.h"
#include "network/video_sender.h"

namespace periscope::network {

constexpr int kWidth = 320;  // two 160x120 eyes: small, so encoding stays cheap
constexpr int kHeight = 120;

inline capture::SyntheticOptions smallPattern() {
  capture::SyntheticOptions o;
  o.width_px = kWidth;
  o.height_px = kHeight;
  o.code_layout.cell_px = 6;
  return o;
}

// Sends the pattern (`opts`: the small one unless told) at fps_hz for `duration`, each frame
// stamped with its send time and coded with its number (from `first`); returns how many were
// sent.
inline int sendFrames(VideoSender& sender, std::chrono::milliseconds duration, double fps_hz = 30,
                      std::uint32_t first = 0,
                      const capture::SyntheticOptions& opts = smallPattern()) {
  core::StereoFrame frame;
  frame.resize(opts.width_px, opts.height_px, core::PixelFormat::kBgr8);
  const core::TimestampNs start = core::Clock::nowNs();
  const core::DurationNs period = core::sToNs(1.0 / fps_hz);
  int n = 0;
  while (core::Clock::nowNs() - start < std::chrono::nanoseconds(duration).count()) {
    const core::TimestampNs t = core::Clock::nowNs();
    capture::drawSyntheticFrame(frame, opts, first + static_cast<std::uint32_t>(n), t);
    frame.capture_ns = t;
    EXPECT_TRUE(sender.send(frame));
    ++n;
    core::Clock::sleepUntilNs(start + n * period);
  }
  return n;
}

// Sends frames on a thread until destroyed.
struct Pump {
  std::atomic<bool> stop{false};
  std::thread thread;
  explicit Pump(VideoSender& sender, double fps_hz = 30,
                capture::SyntheticOptions opts = smallPattern()) {
    thread = std::thread([this, &sender, fps_hz, opts] {
      std::uint32_t n = 0;
      while (!stop.load()) {
        n += static_cast<std::uint32_t>(
            sendFrames(sender, std::chrono::milliseconds(100), fps_hz, n, opts));
      }
    });
  }
  ~Pump() {
    stop.store(true);
    thread.join();
  }
};

// Waits for the next frame in the mailbox; its arrival time, or 0 after `limit`.
inline core::TimestampNs nextFrame(core::FrameMailbox& mailbox, core::StereoFrame& out,
                                   std::chrono::milliseconds limit) {
  const core::TimestampNs deadline = core::Clock::nowNs() + std::chrono::nanoseconds(limit).count();
  while (core::Clock::nowNs() < deadline) {
    if (mailbox.takeNewest(out)) return core::Clock::nowNs();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return 0;
}

// Waits until `pred` holds or `limit` passes.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

// What a watch of a stream saw: every frame taken from the mailbox is checked for capture order
// and, where its frame code can be read, for naming the capture time it arrived with.
struct StreamWatch {
  int frames = 0;
  int read_back = 0;   // frames whose code could be read
  int mismatched = 0;  // read-back codes naming another capture than the frame's (see below)
  int out_of_order = 0;
  core::DurationNs first_mismatch_ns = 0;  // frame's capture time minus its code's, the first one
  core::DurationNs longest_gap_ns = 0;     // the longest wait between two frames: a display freeze
  bool stopped = false;                    // no frame at all for 2 s (the watch ends there)
};

// The source's stated clock uncertainty, for expectStreamKeepsDelivering.
inline std::function<core::DurationNs()> clockUncertainty(const network::NetworkSource& source) {
  return [&source] { return source.stats().clock.uncertainty_ns; };
}

// Watches `mailbox` for `duration` after its first frame (waited for up to 5 s) and checks what
// any stream through loss must hold: it never stops, frames come in capture order, no shown frame
// names another capture, the longest gap stays under `gap_bound`, at least `min_frames` arrive and
// more than half of them have a readable code. `what` names the stream in failures.
// A frame's capture time is the node's, moved into this clock by the shared clock's offset, so it
// can be off by as much as the clock says it may be: `clock_uncertainty` (the source's stated
// uncertainty, asked before each frame) widens the 1 ms bound to the largest it has stated. On a
// loaded machine every reply of the clock's first burst can be slow (1.9 ms seen), and a frame is
// then shown under its own capture, 1.9 ms off, and so said on the HUD.
inline StreamWatch expectStreamKeepsDelivering(
    core::FrameMailbox& mailbox, std::chrono::milliseconds duration,
    std::chrono::milliseconds gap_bound, int min_frames, const std::string& what,
    const std::function<core::DurationNs()>& clock_uncertainty = nullptr) {
  StreamWatch w;
  core::DurationNs bound_ns = core::kNsPerMs;
  const auto widenBound = [&] {
    if (clock_uncertainty) bound_ns = std::max(bound_ns, clock_uncertainty());
  };
  widenBound();
  core::StereoFrame frame;
  if (nextFrame(mailbox, frame, std::chrono::milliseconds(5000)) == 0) {
    w.stopped = true;
    ADD_FAILURE() << what << ": no first frame";
    return w;
  }
  core::TimestampNs last_arrival = core::Clock::nowNs();
  core::TimestampNs last_capture = frame.capture_ns;
  const core::TimestampNs end = last_arrival + std::chrono::nanoseconds(duration).count();
  while (core::Clock::nowNs() < end) {
    widenBound();
    const core::TimestampNs t = nextFrame(mailbox, frame, std::chrono::milliseconds(2000));
    if (t == 0) {
      w.stopped = true;
      break;
    }
    w.longest_gap_ns = std::max(w.longest_gap_ns, t - last_arrival);
    last_arrival = t;
    if (frame.capture_ns <= last_capture) ++w.out_of_order;
    last_capture = frame.capture_ns;
    ++w.frames;
    auto codes = capture::findFrameCodes(capture::viewOf(frame));
    if (codes.empty()) continue;
    ++w.read_back;
    for (const auto& found : codes)
      if (std::llabs(found.code.capture_ns - frame.capture_ns) > bound_ns) {
        if (w.mismatched == 0) w.first_mismatch_ns = frame.capture_ns - found.code.capture_ns;
        ++w.mismatched;
        break;
      }
  }
  EXPECT_FALSE(w.stopped) << what << ": the stream stopped (no frame for 2 s)";
  EXPECT_EQ(w.out_of_order, 0) << what << ": frames out of capture order";
  EXPECT_EQ(w.mismatched, 0) << what << ": frames shown under another capture's time (the first "
                             << core::nsToMs(w.first_mismatch_ns) << " ms off)";
  EXPECT_GE(w.frames, min_frames) << what;
  EXPECT_GT(w.read_back, w.frames / 2) << what << ": frames whose code was read back";
  EXPECT_LT(w.longest_gap_ns, std::chrono::nanoseconds(gap_bound).count())
      << what << ": longest gap " << core::nsToMs(w.longest_gap_ns) << " ms";
  return w;
}

}  // namespace periscope::network
