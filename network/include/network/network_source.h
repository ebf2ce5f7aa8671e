// network/network_source.h — camera.source = "network": the headset's receiving half. RTP from
// the robot node through rtpbin's jitter buffer (network.jitter_buffer_ms), decoded and
// delivered into the same latest-frame mailbox a local camera uses, each frame's capture_ns
// converted from the node's clock to this process's core::Clock through the shared clock.
//
// Only packets from network.node_address (and its ports, check_node_port) are accepted; others
// are dropped and counted. With transport = "srt" the RTP packets come over an SRT connection
// this side calls (to node_address:node_video_port from video_port); SRT's complaints (a wrong
// passphrase, a node gone) are the state's reason and the HUD line's tail, and the caller keeps
// retrying. Nothing listens but the configured video port, the next one (RTCP)
// and GStreamer's client socket for the node's clock.
//
// States: kConnecting until the node's clock is followed and a first frame decodes; kRunning;
// kNoSignal "stream stalled" after network.stall_ms without a frame (the display keeps the
// last frame), back to kRunning with the next one. H.264 loss makes the depayloader ask the
// node for a key frame (RTCP PLI) so the picture returns without waiting for the next IDR.
//
// Threads: its own delivery thread between start() and stop(); status(), stats() and
// hudLine() from any thread. Ownership: the caller owns the source, the mailbox and the
// telemetry stream; both must outlive stop().
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"
#include "core/stereo_source.h"
#include "core/telemetry.h"
#include "network/network_config.h"
#include "network/shared_clock.h"

namespace periscope::network {

struct NetworkSourceStats {
  std::uint64_t frames_received = 0;
  std::uint64_t frames_before_clock = 0;  // decoded before the clock was followed (not shown)
  std::uint64_t frames_without_time = 0;  // carried no capture time (arrival time used)
  std::uint64_t foreign_dropped = 0;      // RTP and RTCP packets not from the node
  std::uint64_t packets_lost = 0;         // never arrived and not rebuilt
  std::uint64_t packets_recovered = 0;    // lost, rebuilt from the node's FEC parity packets
  std::uint64_t packets_resent = 0;  // resends received for a request (RTX; a late one counts too)
  // Missing behind the jitter buffer, neither announced lost nor rebuilt (dropped as too late).
  std::uint64_t packets_lost_silently = 0;
  // Frames not shown because a loss reached them: h264 intra refresh, decoded pictures whose
  // references lost a packet; raw video, frames a packet of which is missing (either would show
  // parts of older frames under this frame's capture time).
  std::uint64_t frames_damaged_dropped = 0;
  std::uint64_t stalls = 0;              // times the stream went quiet for stall_ms
  std::uint64_t key_frame_requests = 0;  // sent while without picture (h264; every 250 ms)
  ClockEstimate clock;
};

class NetworkSource final : public core::StereoSource {
 public:
  // Binds the video ports and starts following the node's clock. raw_width/height_px: the
  // frame size raw video is sent at (camera.width_px/height_px on both sides). `telemetry`:
  // network.csv (NetworkRecord), nullable.
  static core::Result<std::unique_ptr<NetworkSource>> open(const NetworkConfig& config,
                                                           int raw_width_px, int raw_height_px,
                                                           core::TelemetryStream* telemetry);
  ~NetworkSource() override;

  const std::string& name() const override;
  core::SourceStatus status() const override;
  void start(core::FrameMailbox& out) override;
  void stop() noexcept override;

  NetworkSourceStats stats() const;
  std::string hudLine() const;  // "NETWORK: h264, clock offset +0.01 ms +- 0.05 ms, ..."
  int videoPort() const;        // bound port (useful when configured as 0)

 private:
  NetworkSource() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace periscope::network
