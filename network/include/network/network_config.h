// network/network_config.h — the [network] section: where the robot node streams to, which
// addresses and ports each side accepts, codecs and the receiver's jitter buffer.
//
// Ports (UDP, all bound to the configured addresses only; 0 = a free port, for tests):
//   headset_address:video_port      RTP video in        (headset listens)
//   headset_address:video_port + 1  RTCP video in/out   (headset listens and sends from it)
//   node_address:node_video_port    RTP video out       (node sends from it, never listens)
//   node_address:node_video_port+1  RTCP video in/out   (node listens: receiver reports, PLI)
//   node_address:clock_port         the node's network clock (GstNetTimeProvider; node listens)
//   headset_address:audio_port      RTP audio in        (headset listens; RTCP on + 1)
//   node_address:node_audio_port    RTP audio out       (node sends from it; RTCP on + 1)
#pragma once

#include <string>

#include "core/config.h"
#include "core/result.h"

namespace periscope::network {

struct NetworkConfig {
  std::string headset_address = "127.0.0.1";
  int video_port = 5600;
  std::string node_address = "127.0.0.1";
  int node_video_port = 5610;
  int clock_port = 5620;
  // Media is accepted only from node_address, and (true) only from the node's own ports; false
  // accepts any port of node_address (a NAT or a relay in between rewrites ports).
  bool check_node_port = true;
  std::string video_codec = "h264";  // raw | jpeg | h264
  int jpeg_quality = 85;
  int h264_bitrate_kbps = 6000;
  int h264_key_interval_frames = 120;  // longest gap between key frames without a request
  std::string h264_encoder = "auto";   // auto: a hardware encoder when present, else x264
  // Headset: show concealed pictures after a loss. Off by default: a concealed picture is
  // partly an older frame's, so its capture time (and the reprojection built on it) would lie.
  bool h264_conceal_loss = false;
  int mtu_bytes = 1400;          // largest RTP packet
  double jitter_buffer_ms = 10;  // headset: how long packets may wait for reordering
  double stall_ms = 200;         // headset: no frame for this long -> "stream stalled"

  // Audio: the node's [audio] input (the microphone) in its own rtpbin session (RTCP both
  // ways), capture times on the shared clock in the same NTP-64 extension as video.
  std::string audio_codec = "opus";  // off | opus | l16
  int audio_port = 5602;
  int node_audio_port = 5612;
  int audio_packet_ms = 10;  // audio per RTP packet (opus: 5, 10, 20, 40 or 60)
  int opus_bitrate_kbps = 128;
  double audio_jitter_buffer_ms = 10;  // headset: reorder wait, and bridge fill beyond one packet
  double audio_stall_ms = 100;         // headset: no audio for this long -> "stalled" (silence)
};

void bindNetworkConfig(core::ConfigBinder& b, NetworkConfig& c);
// Both addresses are numeric IPv4 or IPv6 literals (the media filter compares them as such);
// the error names the key and the value. Checked before anything starts.
core::Status validateNetworkAddresses(const NetworkConfig& c);

}  // namespace periscope::network
