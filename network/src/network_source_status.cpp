// network/src/network_source_status.cpp — the network camera's state, counters and HUD line,
// read from any thread.
#include <fmt/format.h>

#include "network/network_source.h"
#include "network/src/network_source_impl.h"

namespace periscope::network {

const std::string& NetworkSource::name() const {
  return impl_->name;
}

int NetworkSource::videoPort() const {
  return impl_->video_port;
}

core::SourceStatus NetworkSource::status() const {
  core::SourceStatus s;
  {
    std::lock_guard lock(impl_->mutex);
    s.state = impl_->state;
    s.reason = impl_->reason;
  }
  s.detail = hudLine();
  s.frames = static_cast<std::int64_t>(impl_->frames.load());
  s.retries = impl_->retries.load();
  s.last_frame_ns = impl_->last_frame_ns.load();
  return s;
}

NetworkSourceStats NetworkSource::stats() const {
  NetworkSourceStats s;
  s.frames_received = impl_->frames.load();
  s.frames_before_clock = impl_->frames_before_clock.load();
  s.frames_without_time = impl_->frames_without_time.load();
  s.foreign_dropped = impl_->foreign_dropped.load();
  s.packets_lost = impl_->packets_lost.load();
  s.packets_recovered = impl_->packets_recovered.load();
  s.packets_resent = impl_->readResent();
  s.packets_lost_silently = impl_->packets_lost_silently.load();
  s.frames_damaged_dropped = impl_->frames_damaged_dropped.load();
  s.stalls = impl_->stalls.load();
  s.key_frame_requests = impl_->key_frame_requests.load();
  std::lock_guard lock(impl_->mutex);
  s.clock = impl_->clock_estimate;
  return s;
}

std::string NetworkSource::hudLine() const {
  const NetworkSourceStats s = stats();
  const std::string clock =
      s.clock.synchronised
          ? fmt::format("clock offset {:+.3f} ms +- {:.3f} ms", core::nsToMs(s.clock.offset_ns),
                        core::nsToMs(s.clock.uncertainty_ns))
          : std::string("clock not yet followed");
  std::string srt_problem;
  {
    std::lock_guard lock(impl_->mutex);
    srt_problem = impl_->srt_problem;
  }
  return fmt::format("{}{}, {}, {} frames, {} lost, {} foreign dropped, {} stalls{}",
                     core::enumName(kVideoCodecNames, impl_->config.video_codec),
                     impl_->config.transport == Transport::kSrt ? " over SRT" : "", clock,
                     s.frames_received, s.packets_lost, s.foreign_dropped, s.stalls,
                     srt_problem.empty() ? "" : "; " + srt_problem);
}

}  // namespace periscope::network
