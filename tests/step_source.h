// tests/step_source.h — a camera with no thread of its own, for the loops that read a
// core::StereoSource (record, calibrate): it publishes its next frame when asked for its status
// and the previous one has been taken, so every frame arrives exactly once, in order, whatever the
// machine's load; after the last frame it reports its end state (ended, failed, no signal).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/frame_mailbox.h"
#include "core/stereo_source.h"

namespace periscope::test {

class StepSource : public core::StereoSource {
 public:
  StepSource(std::vector<core::StereoFrame> frames, core::SourceState end_state,
             std::string end_reason = {}, double frame_rate_hz = 0)
      : frames_(std::move(frames)),
        end_state_(end_state),
        end_reason_(std::move(end_reason)),
        rate_hz_(frame_rate_hz) {}

  const std::string& name() const override { return name_; }
  core::SourceStatus status() const override {
    core::SourceStatus s;
    s.frame_rate_hz = rate_hz_;
    s.frames = static_cast<std::int64_t>(next_);
    if (mailbox_ && next_ < frames_.size() &&
        mailbox_->takenCount() == mailbox_->publishedCount()) {
      core::StereoFrame f = frames_[next_];
      f.sequence = static_cast<std::int64_t>(next_++);
      mailbox_->publish(f);
    }
    if (!mailbox_ || next_ < frames_.size() || mailbox_->takenCount() < frames_.size()) {
      s.state = mailbox_ ? core::SourceState::kRunning : core::SourceState::kStopped;
      return s;
    }
    s.state = end_state_;
    s.reason = end_reason_;
    return s;
  }
  void start(core::FrameMailbox& out) override {
    mailbox_ = &out;
    ++starts;
  }
  void stop() noexcept override {
    if (mailbox_) ++stops;
    mailbox_ = nullptr;
  }

  int starts = 0, stops = 0;

 private:
  std::vector<core::StereoFrame> frames_;
  core::SourceState end_state_;
  std::string end_reason_;
  double rate_hz_;
  std::string name_ = "step";
  core::FrameMailbox* mailbox_ = nullptr;
  mutable std::size_t next_ = 0;
};

// `count` BGR8 frames of `width_px` x `height_px`, frame i filled with the value 10 * i + 1.
inline std::vector<core::StereoFrame> flatFrames(int count, int width_px = 64, int height_px = 32) {
  std::vector<core::StereoFrame> frames(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    frames[static_cast<std::size_t>(i)].resize(width_px, height_px, core::PixelFormat::kBgr8);
    for (auto& b : frames[static_cast<std::size_t>(i)].pixels)
      b = static_cast<std::uint8_t>(10 * i + 1);
  }
  return frames;
}

}  // namespace periscope::test
