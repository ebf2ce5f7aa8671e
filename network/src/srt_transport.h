// network/src/srt_transport.h — RTP over SRT (transport = "srt"): where the passphrase comes
// from, the node's listening srtsink and the headset's calling srtsrc, and what SRT says on the
// bus (internal header).
//
// One SRT connection joins the two RTP ports: the node listens on node_address:node_video_port
// and accepts only headset_address (and, with check_node_port, only its video_port); the headset
// calls from headset_address:video_port. The caller is the headset because only a caller learns
// why a handshake failed (a wrong passphrase), and the headset is where the operator looks.
#pragma once

#include <gst/gst.h>

#include <atomic>
#include <cstdint>
#include <string>

#include "core/result.h"
#include "network/network_config.h"
#include "network/src/gst_support.h"

namespace periscope::network::detail {

// SRT's live-mode message size: one RTP packet per SRT message, so the payloader's MTU is capped.
inline constexpr int kSrtPayloadBytes = 1316;
int rtpMtuBytes(const NetworkConfig& c);

// The RTP/RTCP port pair of one side. With SRT only RTCP is bound here (sockets.rtp stays
// empty): SRT binds the RTP port itself, and a just-closed SRT socket may linger on it for a
// moment, so a configured port is not test-bound first. Port 0: a free pair.
struct RtpPorts {
  UdpPair sockets;
  int rtp_port = 0;
};
core::Result<RtpPorts> bindRtpAndRtcp(const std::string& address, int port, bool srt,
                                      const char* what);

// The passphrase: kSrtPassphraseEnv when set and not empty, else network.srt_passphrase. An
// error (missing, wrong length) names both sources and never the value.
core::Result<std::string> srtPassphrase(const NetworkConfig& c);

// GStreamer's SRT elements print their parameters, passphrase included, at DEBUG level; this
// keeps their debug categories at INFO or below whatever GST_DEBUG says. Call once an SRT
// element exists (its plugin registers the categories when it loads).
void quietSrtDebugLog();

// The node's srtsink: listener on node_address:port; callers other than the headset are
// refused and counted in `refused` (which must outlive the element).
void configureSrtListener(GstElement* srtsink, const NetworkConfig& c, int port,
                          const std::string& passphrase, std::atomic<std::uint64_t>* refused);
// The headset's srtsrc: caller from headset_address:local_port to node_address:node_video_port,
// reconnecting by itself after the node vanishes (a capsfilter after it names the RTP caps).
void configureSrtCaller(GstElement* srtsrc, const NetworkConfig& c, int local_port,
                        const std::string& passphrase);

// The newest warning an SRT element posted since the last call ("" if none), worded for the
// operator: "wrong passphrase" when the peer refused ours.
std::string takeSrtWarning(GstElement* pipeline);

}  // namespace periscope::network::detail
