// tests/network_test_support.h — the small stream both network video test programs send and
// read: a synthetic pattern with its frame code, a sender pacing it, and waiting helpers.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "capture/frame_mailbox.h"
#include "capture/synthetic/synthetic_source.h"
#include "core/clock.h"
#include "core/stereo_frame.h"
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

// Sends the pattern at fps_hz for `duration`, each frame stamped with its send time and coded
// with its number (from `first`); returns how many were sent.
inline int sendFrames(VideoSender& sender, std::chrono::milliseconds duration, double fps_hz = 30,
                      std::uint32_t first = 0) {
  core::StereoFrame frame;
  frame.resize(kWidth, kHeight, core::PixelFormat::kBgr8);
  const auto opts = smallPattern();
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
  explicit Pump(VideoSender& sender) {
    thread = std::thread([this, &sender] {
      std::uint32_t n = 0;
      while (!stop.load()) {
        n += static_cast<std::uint32_t>(sendFrames(sender, std::chrono::milliseconds(100), 30, n));
      }
    });
  }
  ~Pump() {
    stop.store(true);
    thread.join();
  }
};

// Waits for the next frame in the mailbox; its arrival time, or 0 after `limit`.
inline core::TimestampNs nextFrame(capture::FrameMailbox& mailbox, core::StereoFrame& out,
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

}  // namespace periscope::network
