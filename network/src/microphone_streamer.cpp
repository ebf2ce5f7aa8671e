// network/src/microphone_streamer.cpp — the node's audio pump: capture ring -> packet blocks ->
// AudioSender, reopening the microphone when it is missing or lost.
#include "network/microphone_streamer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "audio/capture_stream.h"
#include "network/audio_sender.h"

namespace periscope::network {

struct MicrophoneStreamer::Impl {
  audio::AudioConfig audio;
  NetworkConfig network;
  std::unique_ptr<AudioSender> sender;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::atomic<bool> capturing{false};
  std::atomic<std::uint64_t> open_failures{0};
  std::atomic<std::uint64_t> capture_overruns{0};
  mutable std::mutex mutex;  // guards last_error
  std::string last_error;

  void setError(const std::string& why) {
    std::lock_guard lock(mutex);
    last_error = why;
  }
  bool sleepMs(int ms) {  // false once stopping
    const core::TimestampNs until = core::Clock::nowNs() + core::msToNs(ms);
    while (!stop.load()) {
      const core::TimestampNs now = core::Clock::nowNs();
      if (now >= until) return true;
      core::Clock::sleepUntilNs(std::min(until, now + 20 * core::kNsPerMs));
    }
    return false;
  }
  void run();
  // Streams from one open microphone until it fails or the streamer stops.
  void pump(audio::CaptureStream& mic);
};

void MicrophoneStreamer::Impl::pump(audio::CaptureStream& mic) {
  const double rate_hz = mic.sampleRateHz();
  const auto packet_frames =
      static_cast<std::size_t>(std::lround(network.audio_packet_ms * 1e-3 * rate_hz));
  std::vector<float> pending(packet_frames * 2 * 4);
  std::size_t pending_frames = 0;
  core::TimestampNs pending_first_ns = 0;
  std::vector<float> chunk(packet_frames * 2);
  const core::TimestampNs opened_ns = core::Clock::nowNs();
  const core::DurationNs poll_ns =
      std::max<core::DurationNs>(core::kNsPerMs / 2, core::msToNs(network.audio_packet_ms) / 4);
  while (!stop.load()) {
    core::TimestampNs first_ns = 0;
    const std::size_t want = pending.size() / 2 - pending_frames;
    const std::size_t got = mic.read(chunk.data(), std::min(want, chunk.size() / 2), first_ns);
    if (got > 0) {
      if (pending_frames == 0) pending_first_ns = first_ns;
      std::copy_n(chunk.data(), got * 2, pending.data() + pending_frames * 2);
      pending_frames += got;
      while (pending_frames >= packet_frames) {
        if (auto st = sender->send(pending.data(), packet_frames, pending_first_ns); !st) {
          setError(st.error().message);
          spdlog::warn("robot-node: audio: {}", st.error().message);
          return;
        }
        pending_first_ns +=
            static_cast<core::DurationNs>(1e9 * static_cast<double>(packet_frames) / rate_hz);
        std::copy(pending.begin() + static_cast<std::ptrdiff_t>(packet_frames * 2),
                  pending.begin() + static_cast<std::ptrdiff_t>(pending_frames * 2),
                  pending.begin());
        pending_frames -= packet_frames;
      }
      continue;
    }
    const audio::CaptureStatus cs = mic.status();
    capture_overruns.store(cs.overrun_count, std::memory_order_relaxed);
    const core::TimestampNs now = core::Clock::nowNs();
    const core::TimestampNs last = cs.callback_count > 0 ? cs.last_callback_ns : opened_ns;
    if (!mic.active() || now - last > core::kNsPerS) {
      const std::string why = "the microphone stopped (" + cs.description + ")";
      setError(why);
      spdlog::warn("robot-node: audio: {}; reopening", why);
      return;
    }
    core::Clock::sleepUntilNs(now + poll_ns);
  }
}

void MicrophoneStreamer::Impl::run() {
  bool reported = false;
  while (!stop.load()) {
    auto mic = audio::CaptureStream::open(audio);
    if (!mic) {
      open_failures.fetch_add(1, std::memory_order_relaxed);
      setError(mic.error().message);
      if (!reported)
        spdlog::warn("robot-node: audio: {} (retrying every {} ms)", mic.error().message,
                     audio.retry_period_ms);
      reported = true;
      if (!sleepMs(audio.retry_period_ms)) return;
      continue;
    }
    reported = false;
    spdlog::info("robot-node: audio: {}", (*mic)->status().description);
    setError({});
    capturing.store(true);
    pump(**mic);
    capturing.store(false);
    mic->reset();
    if (!stop.load() && !sleepMs(audio.retry_period_ms)) return;
  }
}

core::Result<std::unique_ptr<MicrophoneStreamer>> MicrophoneStreamer::start(
    const audio::AudioConfig& audio, const NetworkConfig& network) {
  auto sender = AudioSender::open(network, audio.sample_rate_hz);
  if (!sender) return sender.error();
  std::unique_ptr<MicrophoneStreamer> s(new MicrophoneStreamer());
  s->impl_ = std::make_unique<Impl>();
  s->impl_->audio = audio;
  s->impl_->network = network;
  s->impl_->sender = std::move(*sender);
  s->impl_->thread = std::thread([impl = s->impl_.get()] { impl->run(); });
  return s;
}

MicrophoneStreamer::~MicrophoneStreamer() {
  impl_->stop.store(true);
  if (impl_->thread.joinable()) impl_->thread.join();
}

MicrophoneStreamerStats MicrophoneStreamer::stats() const {
  MicrophoneStreamerStats s;
  s.capturing = impl_->capturing.load();
  const AudioSenderStats a = impl_->sender->stats();
  s.frames_sent = a.frames_sent;
  s.foreign_rtcp_dropped = a.foreign_rtcp_dropped;
  s.open_failures = impl_->open_failures.load();
  s.capture_overruns = impl_->capture_overruns.load();
  std::lock_guard lock(impl_->mutex);
  s.last_error = impl_->last_error;
  return s;
}

int MicrophoneStreamer::rtpPort() const {
  return impl_->sender->rtpPort();
}

}  // namespace periscope::network
