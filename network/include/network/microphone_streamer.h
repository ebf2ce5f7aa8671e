// network/microphone_streamer.h — the robot node's audio half: the [audio] input
// (audio::CaptureStream on audio.input_device) read in network.audio_packet_ms blocks, each with
// its capture time, and sent through an AudioSender. A microphone that is missing, fails or
// stops calling back is reopened every audio.retry_period_ms; video carries on meanwhile.
//
// Threads: one pump thread between start() and destruction; stats() from any thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "audio/audio_config.h"
#include "core/result.h"
#include "network/network_config.h"

namespace periscope::network {

struct MicrophoneStreamerStats {
  bool capturing = false;  // the microphone is open and calling back
  std::uint64_t frames_sent = 0;
  std::uint64_t open_failures = 0;
  std::uint64_t capture_overruns = 0;
  std::uint64_t foreign_rtcp_dropped = 0;
  std::string last_error;  // why the microphone is not capturing, if it is not
};

class MicrophoneStreamer {
 public:
  // Opens the sender (errors name the key); the microphone is opened by the pump thread.
  static core::Result<std::unique_ptr<MicrophoneStreamer>> start(const audio::AudioConfig& audio,
                                                                 const NetworkConfig& network);
  ~MicrophoneStreamer();
  MicrophoneStreamer(const MicrophoneStreamer&) = delete;
  MicrophoneStreamer& operator=(const MicrophoneStreamer&) = delete;

  MicrophoneStreamerStats stats() const;
  int rtpPort() const;  // the node's bound RTP audio port

 private:
  MicrophoneStreamer() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::network
