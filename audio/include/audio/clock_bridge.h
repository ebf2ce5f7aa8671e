// audio/clock_bridge.h — carries audio between two device clocks: SPSC ring + adaptive resampler.
//
// Threads: push() from the input (producer) callback only, pull() from the output (consumer)
// callback only; status() from any thread. Neither push nor pull allocates, locks or logs: the
// libsamplerate state and the staging buffer are allocated by create().
//
// pull() estimates the fill at its own instant (ring fill plus the frames the producer has
// captured since its last push, from the timestamps both sides pass in), so the block-phase
// sawtooth between the two clocks does not reach the DriftController. An error larger than
// resync_error_frames is a hard resync: excess frames are dropped, or (too empty) output is
// silent until the ring refills to the target; the controller goes back to wide bandwidth.
// setTargetFillFrames() (control thread, for the latency probe) is applied by the next pull in
// the same way: a resync to the new target.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "audio/drift_controller.h"
#include "audio/spsc_ring.h"
#include "core/clock.h"
#include "core/result.h"

namespace periscope::audio {

enum class ResamplerQuality { kSincFastest, kSincMedium, kSincBest, kLinear };

struct ClockBridgeSettings {
  double input_rate_hz = 48000.0;
  double output_rate_hz = 48000.0;
  std::size_t target_fill_frames = 256;
  std::size_t capacity_frames = 8192;
  std::size_t max_block_frames = 4096;  // largest pull() request
  double resync_error_frames = 960;     // 20 ms at 48 kHz
  ResamplerQuality quality = ResamplerQuality::kSincFastest;
  DriftControllerSettings controller{};
  // Fill errors within +-this many frames steer nothing (0: every error steers). A network input
  // arrives a packet at a time, so its fill swings by a packet with no clock error behind it.
  double error_deadband_frames = 0;
};

struct ClockBridgeStatus {
  double fill_frames = 0.0;          // estimated at the last pull (the drift loop's filtered view)
  double ratio = 1.0;                // input frames consumed per output frame, relative to nominal
  std::uint64_t underrun_count = 0;  // pulls that ran out of input mid-block
  std::uint64_t overrun_count = 0;   // pushes that did not fit
  std::uint64_t resync_count = 0;
  bool locked = false;
  bool playing = false;                // false while (re)filling to the target: output is silent
  std::size_t target_fill_frames = 0;  // the target the consumer last applied
};

class ClockBridge {
 public:
  static core::Result<std::unique_ptr<ClockBridge>> create(const ClockBridgeSettings& s);
  ~ClockBridge();
  ClockBridge(const ClockBridge&) = delete;
  ClockBridge& operator=(const ClockBridge&) = delete;

  // Producer thread. `now_ns`: when this block's callback ran (its own clock read, or simulated).
  void push(const float* interleaved, std::size_t frames, core::TimestampNs now_ns);
  // Consumer thread. Always fills `frames` (silence where there is no input). frames must be
  // <= max_block_frames.
  void pull(float* interleaved, std::size_t frames, core::TimestampNs now_ns);

  ClockBridgeStatus status() const;

  // Control thread. Clamped to [1, capacity / 2]; takes effect at the next pull().
  void setTargetFillFrames(std::size_t frames);
  std::size_t capacityFrames() const { return ring_.capacityFrames(); }

 private:
  struct Resampler;
  ClockBridge(const ClockBridgeSettings& s, std::unique_ptr<Resampler> r);
  double estimatedFill(core::TimestampNs now_ns) const;
  void resample(float* out, std::size_t frames, double src_ratio);

  ClockBridgeSettings s_;
  SpscFrameRing ring_;
  std::unique_ptr<Resampler> resampler_;
  DriftController controller_;
  std::unique_ptr<float[]> staging_;  // frames read from the ring but not yet consumed
  std::size_t staging_capacity_frames_ = 0;
  std::size_t staged_begin_ = 0, staged_count_ = 0;
  double src_held_frames_ = 0.0;  // input inside libsamplerate, not yet turned into output
  double last_src_ratio_ = 0.0;
  bool filling_ = true;  // before the first lock or after a low resync: silent until target
  std::size_t target_fill_frames_;                // consumer's copy of the target
  std::atomic<std::size_t> requested_target_{0};  // written by setTargetFillFrames()
  std::atomic<std::size_t> applied_target_{0};
  std::atomic<bool> playing_{false};

  // Producer's last push, for the fill estimate (seqlock: odd while being written).
  std::atomic<std::uint32_t> push_seq_{0};
  std::atomic<core::TimestampNs> last_push_ns_{0};
  std::atomic<std::size_t> last_push_frames_{0};

  std::atomic<double> fill_frames_{0.0};
  std::atomic<double> ratio_{1.0};
  std::atomic<std::uint64_t> underruns_{0}, overruns_{0}, resyncs_{0};
  std::atomic<bool> locked_{false};
};

}  // namespace periscope::audio
