// network/video_sender.h — the robot node's video path: frames in, RTP out through rtpbin (with
// RTCP both ways) to network.headset_address only, each frame stamped with its core::Clock
// capture time in an RFC 6051 NTP-64 header extension.
//
// Codecs: raw (RTP raw video, RFC 4175), jpeg (RFC 2435), h264 (x264 zerolatency, or a hardware
// encoder element when one is installed and h264_encoder = auto). A key frame request from the
// headset (RTCP PLI) makes the encoder send an IDR frame at once.
//
// Transport (network.transport): rtp sends RTP over UDP; srt sends the same RTP packets (the
// NTP-64 extension included) over one encrypted SRT connection the headset calls in on
// (network/src/srt_transport.h). RTCP stays on UDP either way.
//
// Threads: send() from one thread at a time (the node's frame pump); stats() from any thread.
// GStreamer's own threads encode and send. The pipeline starts on the first frame (its size
// and format fix the caps); a frame of another geometry later is refused and counted.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "core/result.h"
#include "core/stereo_frame.h"
#include "network/network_config.h"

namespace periscope::network {

struct VideoSenderStats {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_refused = 0;        // geometry changed mid-stream
  std::uint64_t key_frame_requests = 0;    // from the headset (RTCP PLI/FIR)
  std::uint64_t foreign_rtcp_dropped = 0;  // RTCP from anyone but the headset
  std::uint64_t srt_callers_refused = 0;   // transport srt: callers other than the headset
  std::uint64_t resend_requests = 0;       // retransmission: packets the headset asked for
  std::uint64_t packets_resent = 0;        // of those: still in the history, so resent
  std::string encoder;                     // element that encodes ("x264enc", "jpegenc", "")
  std::string error;                       // the pipeline's first error, if it failed
};

class VideoSender {
 public:
  // Binds node_address:node_video_port (RTP out; SRT listens there once the first frame
  // comes) and the next port (RTCP); sends only to headset_address:video_port (+1). Errors
  // name the key that is wrong; srt without a valid passphrase is an error.
  static core::Result<std::unique_ptr<VideoSender>> open(const NetworkConfig& config,
                                                         double fps_hz);
  ~VideoSender();
  VideoSender(const VideoSender&) = delete;
  VideoSender& operator=(const VideoSender&) = delete;

  // Sends one frame; frame.capture_ns is node core::Clock time. Never blocks on the network
  // (a full queue drops the oldest frame inside the pipeline).
  core::Status send(const core::StereoFrame& frame);
  VideoSenderStats stats() const;
  int rtpPort() const { return rtp_port_; }  // bound ports (useful when configured as 0)
  int rtcpPort() const { return rtp_port_ + 1; }
  // The largest RTP packet (UDP payload) this sender sends: network.mtu_bytes, or with 0 (auto)
  // the path's, asked of the kernel once in open() and logged (SRT caps it lower still).
  int mtuBytes() const;

 private:
  VideoSender() = default;
  core::Status startPipeline(const core::StereoFrame& first);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rtp_port_ = 0;
};

}  // namespace periscope::network
