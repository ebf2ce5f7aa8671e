// capture/pair/pair_source.cpp — pairing two eye sources by nearest capture time.
#include "capture/pair/pair_source.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cstring>
#include <mutex>
#include <thread>

namespace periscope::capture {
namespace {

constexpr int kHistory = 4;

// A few recent, not yet paired frames of one eye, oldest first (buffers swap, never copy).
struct EyeHistory {
  std::array<core::StereoFrame, kHistory> frames;
  int count = 0;

  core::StereoFrame& slotForNew(std::int64_t& unpaired) {
    if (count == kHistory) {  // full: the oldest can no longer win
      dropFront(1);
      ++unpaired;
    }
    return frames[static_cast<std::size_t>(count++)];
  }
  void dropFront(int n) {
    for (int i = n; i < count; ++i)
      std::swap(frames[static_cast<std::size_t>(i - n)], frames[static_cast<std::size_t>(i)]);
    count -= n;
  }
};

class PairSourceImpl final : public PairSource {
 public:
  PairSourceImpl(std::unique_ptr<core::StereoSource> left,
                 std::unique_ptr<core::StereoSource> right, core::DurationNs max_skew_ns)
      : left_(std::move(left)),
        right_(std::move(right)),
        max_skew_ns_(max_skew_ns),
        name_("pair (" + left_->name() + ", " + right_->name() + ")") {}
  ~PairSourceImpl() override { stop(); }

  const std::string& name() const override { return name_; }

  core::SourceStatus status() const override {
    core::SourceStatus s;
    const core::SourceStatus l = left_->status(), r = right_->status();
    {
      std::lock_guard lock(mutex_);
      s.state = state_;
      s.reason = reason_;
    }
    if (s.state != core::SourceState::kStopped) {
      for (const auto& [eye, st] : {std::pair{"left", &l}, std::pair{"right", &r}}) {
        if (st->state == core::SourceState::kNoSignal || st->state == core::SourceState::kEnded ||
            st->state == core::SourceState::kFailed) {
          s.state = st->state;
          s.reason = std::string(eye) + ": " + st->reason;
          break;
        }
      }
    }
    s.frames = frames_.load();
    s.retries = l.retries + r.retries;
    s.failures = l.failures + r.failures;
    s.last_frame_ns = last_frame_ns_.load();
    s.frame_rate_hz = std::min(l.frame_rate_hz, r.frame_rate_hz);
    const PairSkewStats k = skewStats();
    s.detail = "pairs " + std::to_string(k.pairs) + ", unpaired " + std::to_string(k.unpaired) +
               ", skew last " + std::to_string(core::nsToMs(k.last_skew_ns)) + " ms, max " +
               std::to_string(core::nsToMs(k.max_abs_skew_ns)) + " ms";
    return s;
  }

  PairSkewStats skewStats() const override {
    return {pairs_.load(), unpaired_.load(), last_skew_ns_.load(), max_abs_skew_ns_.load()};
  }

  void start(core::FrameMailbox& out) override {
    assert(!thread_.joinable() && "PairSource::start() called twice without stop()");
    stop_ = false;
    setState(core::SourceState::kConnecting, {});
    left_->start(left_box_);
    right_->start(right_box_);
    thread_ = std::thread([this, &out] { run(out); });
  }

  void stop() noexcept override {
    if (!thread_.joinable()) return;
    stop_ = true;
    thread_.join();
    left_->stop();
    right_->stop();
    setState(core::SourceState::kStopped, {});
  }

 private:
  void setState(core::SourceState s, std::string reason) {
    std::lock_guard lock(mutex_);
    state_ = s;
    reason_ = std::move(reason);
  }

  void run(core::FrameMailbox& out) {
    EyeHistory left, right;
    core::StereoFrame incoming, combined;
    std::int64_t sequence = 0, unpaired = 0;
    while (!stop_.load()) {
      bool any = false;
      if (left_box_.takeNewest(incoming)) {
        std::swap(left.slotForNew(unpaired), incoming);
        any = true;
      }
      if (right_box_.takeNewest(incoming)) {
        std::swap(right.slotForNew(unpaired), incoming);
        any = true;
      }
      while (left.count > 0 && right.count > 0) {
        int best_l = 0, best_r = 0;
        core::DurationNs best = INT64_MAX;
        for (int i = 0; i < left.count; ++i)
          for (int j = 0; j < right.count; ++j) {
            const core::DurationNs d =
                std::abs(right.frames[static_cast<std::size_t>(j)].capture_ns -
                         left.frames[static_cast<std::size_t>(i)].capture_ns);
            if (d < best) best = d, best_l = i, best_r = j;
          }
        if (best <= max_skew_ns_) {
          const auto& l = left.frames[static_cast<std::size_t>(best_l)];
          const auto& r = right.frames[static_cast<std::size_t>(best_r)];
          if (combine(l, r, combined)) {
            combined.sequence = sequence++;
            out.publish(combined);
            frames_.fetch_add(1);
            last_frame_ns_.store(combined.capture_ns);
            const core::DurationNs skew = r.capture_ns - l.capture_ns;
            last_skew_ns_.store(skew);
            max_abs_skew_ns_.store(std::max(max_abs_skew_ns_.load(), std::abs(skew)));
            pairs_.fetch_add(1);
            setStateIfChanged(core::SourceState::kRunning, {});
          }
          unpaired += best_l + best_r;  // older frames skipped on either side
          left.dropFront(best_l + 1);
          right.dropFront(best_r + 1);
        } else {
          // No partner close enough: the older of the two oldest frames can only get worse.
          EyeHistory& older =
              left.frames[0].capture_ns <= right.frames[0].capture_ns ? left : right;
          older.dropFront(1);
          ++unpaired;
        }
      }
      unpaired_.store(unpaired);
      if (!any) std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }

  bool combine(const core::StereoFrame& l, const core::StereoFrame& r, core::StereoFrame& out) {
    if (l.height_px != r.height_px || l.format != r.format) {
      setStateIfChanged(core::SourceState::kNoSignal,
                        "left and right eyes differ in height or pixel format (" +
                            std::to_string(l.width_px) + "x" + std::to_string(l.height_px) + " " +
                            core::pixelFormatName(l.format) + " vs " + std::to_string(r.width_px) +
                            "x" + std::to_string(r.height_px) + " " +
                            core::pixelFormatName(r.format) + ")");
      return false;
    }
    out.resize(l.width_px + r.width_px, l.height_px, l.format);
    out.capture_ns = std::min(l.capture_ns, r.capture_ns);
    for (int y = 0; y < l.height_px; ++y) {
      std::memcpy(out.row(y), l.row(y), l.strideBytes());
      std::memcpy(out.row(y) + l.strideBytes(), r.row(y), r.strideBytes());
    }
    return true;
  }

  void setStateIfChanged(core::SourceState s, std::string reason) {
    std::lock_guard lock(mutex_);
    if (state_ == s && reason_ == reason) return;
    state_ = s;
    reason_ = std::move(reason);
  }

  std::unique_ptr<core::StereoSource> left_, right_;
  core::DurationNs max_skew_ns_;
  std::string name_;
  core::FrameMailbox left_box_, right_box_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  core::SourceState state_ = core::SourceState::kStopped;
  std::string reason_;
  std::atomic<std::int64_t> frames_{0}, pairs_{0}, unpaired_{0};
  std::atomic<core::TimestampNs> last_frame_ns_{0};
  std::atomic<core::DurationNs> last_skew_ns_{0}, max_abs_skew_ns_{0};
};

}  // namespace

core::Result<std::unique_ptr<PairSource>> makePairSource(std::unique_ptr<core::StereoSource> left,
                                                         std::unique_ptr<core::StereoSource> right,
                                                         double max_skew_ms) {
  if (!left || !right) return core::Error{"pair source: both a left and a right source are needed"};
  if (!(max_skew_ms > 0)) return core::Error{"pair source: max_skew_ms must be positive"};
  return std::unique_ptr<PairSource>(std::make_unique<PairSourceImpl>(
      std::move(left), std::move(right), core::msToNs(max_skew_ms)));
}

}  // namespace periscope::capture
