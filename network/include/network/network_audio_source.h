// network/network_audio_source.h — audio.input = "network": the headset's receiving half of the
// robot node's microphone. RTP from network.node_address through rtpbin's jitter buffer
// (network.audio_jitter_buffer_ms), decoded (opus, with packet loss concealment, or l16) and
// delivered into the passthrough's drift-locked bridge (core::StreamInput), so the headset's
// output device clock rules. Each block's capture time (node clock, NTP-64 extension) is
// converted through the shared clock to give the network delay.
//
// Only packets from network.node_address (and its audio ports, check_node_port) are accepted;
// others are dropped and counted. Nothing listens but audio_port, the next one (RTCP) and
// GStreamer's client socket for the node's clock.
//
// Samples that arrive before the node's clock is followed are dropped (their age is unknown).
// States: kWaiting until the first samples; kPlaying; kStalled after network.audio_stall_ms
// without samples (the bridge plays silence), kPlaying again with the next ones. Samples
// older than the jitter buffer plus 200 ms when they arrive (concealment for a whole outage,
// a backlog) are dropped, not played late. A lost l16 packet is filled with silence.
//
// Threads: its own delivery thread between start() and stop(); status() from any thread.
#pragma once

#include <memory>

#include "core/result.h"
#include "core/stream_input.h"
#include "network/network_config.h"

namespace periscope::network {

class NetworkAudioSource final : public core::StreamInput {
 public:
  // Binds the audio ports and starts following the node's clock. `l16_rate_hz`: the rate an
  // l16 stream is sent at (audio.sample_rate_hz on both sides; opus is always 48 kHz).
  static core::Result<std::unique_ptr<NetworkAudioSource>> open(const NetworkConfig& config,
                                                                double l16_rate_hz);
  ~NetworkAudioSource() override;

  double sampleRateHz() const override;
  std::size_t blockFrames() const override;
  std::size_t jitterFrames() const override;
  core::Status start(core::StreamSink& sink) override;
  void stop() noexcept override;
  core::StreamInputStatus status() const override;
  int audioPort() const;  // bound port (useful when configured as 0)

 private:
  NetworkAudioSource() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::network
