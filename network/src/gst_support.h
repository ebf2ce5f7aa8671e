// network/src/gst_support.h — GStreamer plumbing the network backends share: lazy gst_init,
// owning pointers, bound UDP sockets and the sender-address filter (internal header).
#pragma once

#include <gio/gio.h>
#include <gst/gst.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "core/result.h"
#include "network/network_config.h"

namespace periscope::network::detail {

// gst_init on first use (never at process start-up: commands that stream nothing pay nothing),
// then a check that every element in `elements` is installed; the error names the missing
// element and the Debian package that has it.
core::Status ensureGstreamer(std::initializer_list<const char*> elements);

struct GstObjectUnref {
  void operator()(gpointer p) const { gst_object_unref(p); }
};
template <class T>
using GstPtr = std::unique_ptr<T, GstObjectUnref>;

struct GObjectUnref {
  void operator()(gpointer p) const { g_object_unref(p); }
};
using SocketPtr = std::unique_ptr<GSocket, GObjectUnref>;

// A UDP socket bound to address:port (port 0: a free one). No SO_REUSEADDR: a port another
// process holds is an error naming it, not a silently shared socket.
core::Result<SocketPtr> bindUdpSocket(const std::string& address, int port, const char* what);
int localPort(GSocket* socket);
bool isNumericAddress(const std::string& address);

// Two sockets on consecutive ports (RTP on port, RTCP on port + 1); port 0: a free pair.
struct UdpPair {
  SocketPtr rtp;
  SocketPtr rtcp;
};
core::Result<UdpPair> bindUdpPair(const std::string& address, int port, const char* what);

// The RTP payload type of `codec`'s packets (26 for JPEG, RFC 3551; 96 dynamic otherwise).
int rtpPayloadType(VideoCodec codec);

// Whether `c`'s video stream resends lost packets (RTX): retransmission on, over RTP, jpeg or
// h264 (raw video's datagram rate is its limit on a LAN, and SRT resends by itself).
inline bool usesRetransmission(const NetworkConfig& c) {
  return c.retransmission && c.transport == Transport::kRtp && c.video_codec != VideoCodec::kRaw;
}

// rtprtxsend's and rtprtxreceive's payload-type-map for `codec` (both take original -> RTX
// payload type): media and ULPFEC parity. The caller frees it.
GstStructure* rtxPayloadTypeMap(VideoCodec codec);

// The pipeline description's payloader/depayloader caps for `codec` .
std::string rtpCaps(VideoCodec codec, int width_px, int height_px);

// The same for audio: codec opus (48 kHz) or l16 (at rate_hz), stereo.
std::string rtpAudioCaps(AudioCodec codec, int rate_hz);

// The RFC 6051 64-bit NTP header extension, id 1, on every packet (a depayloader reads the
// extension of the packet that completes a frame, so each packet carries it).
core::Status addNtp64Extension(GstElement* payloader_or_depayloader);

// gst_parse_launch of `description`; the error names `what` ("video sender pipeline") and
// GStreamer's reason, and nothing is leaked when the description is refused.
core::Result<GstPtr<GstElement>> parsePipeline(const std::string& description,
                                               std::string_view what);

// A pad probe (GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) counting the jitter buffer's packet-lost
// events into the std::atomic<std::uint64_t> passed as its user data.
GstPadProbeReturn countLostPackets(GstPad* pad, GstPadProbeInfo* info, gpointer counter);

// Drops every buffer on `pad` whose sender (GstNetAddressMeta, udpsrc's) is not `address`
// (and, when `port` > 0, not from that port), counting them in `dropped`. The counter must
// outlive the pad.
void filterSender(GstPad* pad, const std::string& address, int port,
                  std::atomic<std::uint64_t>* dropped);

// The pipeline's first error message, if any (bus polled, non-blocking).
std::string takeBusError(GstElement* pipeline);

GstElement* childByName(GstElement* pipeline, const char* name);  // borrowed; nullptr if absent

}  // namespace periscope::network::detail
