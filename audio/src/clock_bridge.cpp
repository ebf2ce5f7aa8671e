// audio/clock_bridge.cpp — ring + libsamplerate variable-ratio resampling + drift loop.
#include "audio/clock_bridge.h"

#include <samplerate.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <string>

namespace periscope::audio {

struct ClockBridge::Resampler {
  SRC_STATE* state = nullptr;
  ~Resampler() {
    if (state) src_delete(state);
  }
};

namespace {
int srcType(ResamplerQuality q) {
  switch (q) {
    case ResamplerQuality::kSincBest:
      return SRC_SINC_BEST_QUALITY;
    case ResamplerQuality::kSincMedium:
      return SRC_SINC_MEDIUM_QUALITY;
    case ResamplerQuality::kLinear:
      return SRC_LINEAR;
    case ResamplerQuality::kSincFastest:
      break;
  }
  return SRC_SINC_FASTEST;
}
}  // namespace

core::Result<std::unique_ptr<ClockBridge>> ClockBridge::create(const ClockBridgeSettings& s) {
  if (s.target_fill_frames * 2 > s.capacity_frames)
    return core::Error{"clock bridge: target fill " + std::to_string(s.target_fill_frames) +
                       " frames needs a ring of at least twice that (" +
                       std::to_string(s.capacity_frames) + ")"};
  int err = 0;
  auto r = std::make_unique<Resampler>();
  r->state = src_new(srcType(s.quality), 2, &err);
  if (!r->state) return core::Error{std::string("libsamplerate: ") + src_strerror(err)};
  return std::unique_ptr<ClockBridge>(new ClockBridge(s, std::move(r)));
}

ClockBridge::ClockBridge(const ClockBridgeSettings& s, std::unique_ptr<Resampler> r)
    : s_(s),
      ring_(s.capacity_frames),
      resampler_(std::move(r)),
      controller_(s.controller),
      target_fill_frames_(s.target_fill_frames),
      requested_target_(s.target_fill_frames),
      applied_target_(s.target_fill_frames) {
  // Enough for one pull at the fastest allowed consumption plus the resampler's appetite.
  staging_capacity_frames_ =
      static_cast<std::size_t>(std::ceil(s.max_block_frames * (1.0 + s.controller.max_correction) *
                                         s.input_rate_hz / s.output_rate_hz)) +
      64;
  staging_ = std::make_unique<float[]>(staging_capacity_frames_ * 2);
}

ClockBridge::~ClockBridge() = default;

void ClockBridge::push(const float* in, std::size_t frames, core::TimestampNs now_ns) {
  const std::size_t written = ring_.write(in, frames);
  if (written < frames) overruns_.fetch_add(1, std::memory_order_relaxed);
  const std::uint32_t seq = push_seq_.load(std::memory_order_relaxed);
  push_seq_.store(seq + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  last_push_ns_.store(now_ns, std::memory_order_relaxed);
  last_push_frames_.store(frames, std::memory_order_relaxed);
  push_seq_.store(seq + 2, std::memory_order_release);
}

double ClockBridge::estimatedFill(core::TimestampNs now_ns) const {
  for (int attempt = 0; attempt < 4; ++attempt) {
    const std::uint32_t before = push_seq_.load(std::memory_order_acquire);
    if (before & 1u) continue;
    const double fill = static_cast<double>(ring_.fill());
    const core::TimestampNs t = last_push_ns_.load(std::memory_order_relaxed);
    const double block = static_cast<double>(last_push_frames_.load(std::memory_order_relaxed));
    std::atomic_thread_fence(std::memory_order_acquire);
    if (push_seq_.load(std::memory_order_relaxed) != before) continue;
    // Frames the producer has captured but not yet pushed, at most one block.
    const double since = std::clamp(core::nsToS(now_ns - t) * s_.input_rate_hz, 0.0, block);
    return fill + since + static_cast<double>(staged_count_) + src_held_frames_;
  }
  // Producer busy: plain fill.
  return static_cast<double>(ring_.fill() + staged_count_) + src_held_frames_;
}

void ClockBridge::pull(float* out, std::size_t frames, core::TimestampNs now_ns) {
  assert(frames <= s_.max_block_frames && "pull() larger than max_block_frames: chunk it");
  const std::size_t requested = requested_target_.load(std::memory_order_relaxed);
  bool retarget = false;
  if (requested != target_fill_frames_) {  // a new target from the probe: resync to it
    target_fill_frames_ = requested;
    applied_target_.store(requested, std::memory_order_relaxed);
    controller_.reset();
    retarget = true;
  }
  const double target = static_cast<double>(target_fill_frames_);
  const double fill = estimatedFill(now_ns);
  fill_frames_.store(fill, std::memory_order_relaxed);
  double error = fill - target;
  const double dt_s = static_cast<double>(frames) / s_.output_rate_hz;
  if (filling_) {
    std::memset(out, 0, frames * 2 * sizeof(float));
    if (fill >= target) {
      filling_ = false;
      controller_.relock();
    }
    playing_.store(!filling_, std::memory_order_relaxed);
    return;
  }
  if (retarget || std::fabs(error) > s_.resync_error_frames) {
    if (!retarget) resyncs_.fetch_add(1, std::memory_order_relaxed);
    controller_.relock();
    if (error > 0) {
      const auto excess = static_cast<std::size_t>(error);
      const std::size_t from_staging = std::min(excess, staged_count_);
      staged_begin_ += from_staging;
      staged_count_ -= from_staging;
      ring_.discard(excess - from_staging);
      error = estimatedFill(now_ns) - target;
    } else {
      filling_ = true;
      playing_.store(false, std::memory_order_relaxed);
      std::memset(out, 0, frames * 2 * sizeof(float));
      return;
    }
  }
  const double steering =
      std::copysign(std::max(0.0, std::fabs(error) - s_.error_deadband_frames), error);
  const double correction = controller_.update(steering, dt_s);
  // The loop's filtered view; with a dead band that filters the steering, not the fill.
  fill_frames_.store(
      s_.error_deadband_frames > 0 ? fill : target + controller_.filteredErrorFrames(),
      std::memory_order_relaxed);
  locked_.store(controller_.locked(), std::memory_order_relaxed);
  const double ratio = 1.0 + correction;  // input consumed per output, relative to nominal
  ratio_.store(ratio, std::memory_order_relaxed);
  resample(out, frames, (s_.output_rate_hz / s_.input_rate_hz) / ratio);
  playing_.store(!filling_, std::memory_order_relaxed);
}

void ClockBridge::setTargetFillFrames(std::size_t frames) {
  requested_target_.store(std::clamp<std::size_t>(frames, 1, ring_.capacityFrames() / 2),
                          std::memory_order_relaxed);
}

void ClockBridge::resample(float* out, std::size_t frames, double src_ratio) {
  // libsamplerate ramps linearly from the previous ratio to this one across the call.
  const double mean_ratio = last_src_ratio_ > 0 ? 0.5 * (last_src_ratio_ + src_ratio) : src_ratio;
  last_src_ratio_ = src_ratio;
  std::size_t produced = 0;
  while (produced < frames) {
    const std::size_t remaining = frames - produced;
    if (staged_count_ == 0) {
      // Take only what this block needs, so the rest stays in the ring and counts as fill.
      const auto want = std::min<std::size_t>(
          static_cast<std::size_t>(std::ceil(static_cast<double>(remaining) / src_ratio)) + 1,
          staging_capacity_frames_);
      staged_begin_ = 0;
      staged_count_ = ring_.read(staging_.get(), want);
      if (staged_count_ == 0) {
        underruns_.fetch_add(1, std::memory_order_relaxed);
        std::memset(out + produced * 2, 0, remaining * 2 * sizeof(float));
        filling_ = true;  // refill to the target before playing again
        return;
      }
    }
    SRC_DATA d{};
    d.data_in = staging_.get() + staged_begin_ * 2;
    d.input_frames = static_cast<long>(staged_count_);
    d.data_out = out + produced * 2;
    d.output_frames = static_cast<long>(remaining);
    d.end_of_input = 0;
    d.src_ratio = src_ratio;
    if (src_process(resampler_->state, &d) != 0) {
      std::memset(out + produced * 2, 0, remaining * 2 * sizeof(float));
      return;
    }
    if (d.input_frames_used == 0 && d.output_frames_gen == 0) {  // cannot happen; never spin
      std::memset(out + produced * 2, 0, remaining * 2 * sizeof(float));
      return;
    }
    // The converter keeps input inside itself; count it, or the loop sees a fill that is not
    // there (and oscillates). Bounded error: the ramp approximation telescopes.
    src_held_frames_ += static_cast<double>(d.input_frames_used) -
                        static_cast<double>(d.output_frames_gen) / mean_ratio;
    staged_begin_ += static_cast<std::size_t>(d.input_frames_used);
    staged_count_ -= static_cast<std::size_t>(d.input_frames_used);
    produced += static_cast<std::size_t>(d.output_frames_gen);
  }
}

ClockBridgeStatus ClockBridge::status() const {
  ClockBridgeStatus st;
  st.fill_frames = fill_frames_.load(std::memory_order_relaxed);
  st.ratio = ratio_.load(std::memory_order_relaxed);
  st.underrun_count = underruns_.load(std::memory_order_relaxed);
  st.overrun_count = overruns_.load(std::memory_order_relaxed);
  st.resync_count = resyncs_.load(std::memory_order_relaxed);
  st.locked = locked_.load(std::memory_order_relaxed);
  st.playing = playing_.load(std::memory_order_relaxed);
  st.target_fill_frames = applied_target_.load(std::memory_order_relaxed);
  return st;
}

}  // namespace periscope::audio
