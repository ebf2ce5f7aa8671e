// network/audio_sender.h — the robot node's audio path: microphone blocks in, RTP out through
// an rtpbin of its own (RTCP both ways) to network.headset_address:audio_port only, each packet
// stamped with its core::Clock capture time in the RFC 6051 NTP-64 header extension (the one
// video uses, read against the same shared clock).
//
// Codecs (network.audio_codec): opus (opusenc, restricted low delay, network.audio_packet_ms
// frames; the headset conceals lost packets) or l16 (16-bit big-endian PCM, RFC 3551).
//
// Threads: send() from one thread at a time (the node's audio pump); stats() from any thread.
// GStreamer's own threads encode and send. The pipeline starts in open().
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "core/clock.h"
#include "core/result.h"
#include "network/network_config.h"

namespace periscope::network {

struct AudioSenderStats {
  std::uint64_t frames_sent = 0;           // stereo sample frames handed to the pipeline
  std::uint64_t foreign_rtcp_dropped = 0;  // RTCP from anyone but the headset
  std::string error;                       // the pipeline's first error, if it failed
};

class AudioSender {
 public:
  // Binds node_address:node_audio_port (RTP out) and the next port (RTCP); sends only to
  // headset_address:audio_port (+1). `sample_rate_hz`: the microphone's rate (opus resamples to
  // 48 kHz; l16 streams at it). Errors name the key that is wrong.
  static core::Result<std::unique_ptr<AudioSender>> open(const NetworkConfig& config,
                                                         double sample_rate_hz);
  ~AudioSender();
  AudioSender(const AudioSender&) = delete;
  AudioSender& operator=(const AudioSender&) = delete;

  // Sends `frames` interleaved stereo float frames, the first captured at `first_capture_ns`
  // (node core::Clock). Never blocks on the network.
  core::Status send(const float* interleaved, std::size_t frames,
                    core::TimestampNs first_capture_ns);
  AudioSenderStats stats() const;
  int rtpPort() const { return rtp_port_; }  // bound ports (useful when configured as 0)

 private:
  AudioSender() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rtp_port_ = 0;
};

}  // namespace periscope::network
