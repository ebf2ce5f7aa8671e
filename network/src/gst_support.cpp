// network/src/gst_support.cpp — lazy GStreamer start, sockets and the sender filter.
#include "network/src/gst_support.h"

#include <gst/net/gstnetaddressmeta.h>
#include <gst/rtp/gstrtphdrext.h>
#include <sys/socket.h>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <utility>

namespace periscope::network::detail {
namespace {

const char* packageOf(const std::string& element) {
  if (element == "x264enc") return "gstreamer1.0-plugins-ugly";
  if (element == "avdec_h264") return "gstreamer1.0-libav";
  if (element == "srtsink" || element == "srtsrc" || element == "rtpjitterbuffer")
    return "gstreamer1.0-plugins-bad";
  if (element == "appsrc" || element == "appsink" || element == "videoconvert" ||
      element == "opusenc" || element == "opusdec" || element == "audioconvert")
    return "gstreamer1.0-plugins-base";
  return "gstreamer1.0-plugins-good";
}

}  // namespace

core::Status ensureGstreamer(std::initializer_list<const char*> elements) {
  static std::once_flag once;
  static std::string init_error;
  std::call_once(once, [] {
    GError* err = nullptr;
    if (!gst_init_check(nullptr, nullptr, &err)) {
      init_error = std::string("GStreamer failed to start: ") + (err ? err->message : "unknown");
      if (err) g_error_free(err);
    }
  });
  if (!init_error.empty()) return core::Error{init_error};
  for (const char* e : elements) {
    GstElementFactory* f = gst_element_factory_find(e);
    if (!f)
      return core::Error{std::string("GStreamer element '") + e +
                         "' is not installed (Debian: " + packageOf(e) + ")"};
    gst_object_unref(f);
  }
  return {};
}

core::Result<SocketPtr> bindUdpSocket(const std::string& address, int port, const char* what) {
  GInetAddress* inet = g_inet_address_new_from_string(address.c_str());
  if (!inet)
    return core::Error{std::string(what) + ": '" + address +
                       "' is not a numeric IPv4 or IPv6 address"};
  GError* err = nullptr;
  SocketPtr socket(g_socket_new(g_inet_address_get_family(inet), G_SOCKET_TYPE_DATAGRAM,
                                G_SOCKET_PROTOCOL_UDP, &err));
  if (!socket) {
    g_object_unref(inet);
    std::string msg = std::string(what) + ": no UDP socket: " + (err ? err->message : "?");
    if (err) g_error_free(err);
    return core::Error{msg};
  }
  // A raw 1280x480 frame is 1.8 MB in one burst of datagrams: the default socket buffers
  // (about 200 kB) would drop most of it. SO_RCVBUFFORCE passes net.core.rmem_max where the
  // process may (CAP_NET_ADMIN); otherwise the kernel caps SO_RCVBUF at that limit.
  constexpr gint kBufferBytes = 8 * 1024 * 1024;
  if (!g_socket_set_option(socket.get(), SOL_SOCKET, SO_RCVBUFFORCE, kBufferBytes, nullptr))
    g_socket_set_option(socket.get(), SOL_SOCKET, SO_RCVBUF, kBufferBytes, nullptr);
  if (!g_socket_set_option(socket.get(), SOL_SOCKET, SO_SNDBUFFORCE, kBufferBytes, nullptr))
    g_socket_set_option(socket.get(), SOL_SOCKET, SO_SNDBUF, kBufferBytes, nullptr);
  GSocketAddress* sa = g_inet_socket_address_new(inet, static_cast<guint16>(port));
  g_object_unref(inet);
  const gboolean ok = g_socket_bind(socket.get(), sa, FALSE, &err);
  g_object_unref(sa);
  if (!ok) {
    std::string msg = std::string(what) + ": cannot bind " + address + ":" + std::to_string(port) +
                      ": " + (err ? err->message : "?");
    if (err) g_error_free(err);
    return core::Error{msg};
  }
  return socket;
}

bool isNumericAddress(const std::string& address) {
  GInetAddress* inet = g_inet_address_new_from_string(address.c_str());
  if (inet) g_object_unref(inet);
  return inet != nullptr;
}

int localPort(GSocket* socket) {
  GSocketAddress* sa = g_socket_get_local_address(socket, nullptr);
  if (!sa) return 0;
  const int port = g_inet_socket_address_get_port(G_INET_SOCKET_ADDRESS(sa));
  g_object_unref(sa);
  return port;
}

core::Result<UdpPair> bindUdpPair(const std::string& address, int port, const char* what) {
  std::string last_error;
  for (int attempt = 0; attempt < (port == 0 ? 32 : 1); ++attempt) {
    auto rtp = bindUdpSocket(address, port, what);
    if (!rtp) return rtp.error();
    const int rtp_port = localPort(rtp->get());
    if (rtp_port >= 65535) continue;
    auto rtcp = bindUdpSocket(address, rtp_port + 1, what);
    if (rtcp) return UdpPair{std::move(*rtp), std::move(*rtcp)};
    last_error = rtcp.error().message;
  }
  return core::Error{last_error};
}

int rtpPayloadType(VideoCodec codec) {
  return codec == VideoCodec::kJpeg ? 26 : 96;
}

GstStructure* rtxPayloadTypeMap(VideoCodec codec) {
  GstStructure* map = gst_structure_new_empty("application/x-rtp-pt-map");
  for (auto [original, rtx] : {std::pair{rtpPayloadType(codec), kRtxPayloadType},
                               std::pair{kFecPayloadType, kFecRtxPayloadType}})
    gst_structure_set(map, std::to_string(original).c_str(), G_TYPE_UINT, static_cast<guint>(rtx),
                      nullptr);
  return map;
}

std::string rtpCaps(VideoCodec codec, int width_px, int height_px) {
  std::string caps = "application/x-rtp,media=video,clock-rate=90000,";
  if (codec == VideoCodec::kRaw)
    caps += "encoding-name=RAW,payload=" + std::to_string(rtpPayloadType(codec)) +
            ",sampling=BGR,depth=(string)8,width=(string)" + std::to_string(width_px) +
            ",height=(string)" + std::to_string(height_px);
  else if (codec == VideoCodec::kJpeg)
    caps += "encoding-name=JPEG,payload=" + std::to_string(rtpPayloadType(codec));
  else
    caps += "encoding-name=H264,payload=" + std::to_string(rtpPayloadType(codec)) +
            ",rtcp-fb-nack-pli=(boolean)true";
  return caps + ",extmap-1=(string)urn:ietf:params:rtp-hdrext:ntp-64";
}

std::string rtpAudioCaps(AudioCodec codec, int rate_hz) {
  std::string caps = "application/x-rtp,media=audio,payload=96,";
  if (codec == AudioCodec::kOpus)
    caps += "clock-rate=48000,encoding-name=OPUS,encoding-params=(string)2,sprop-stereo=(string)1";
  else
    caps += "clock-rate=" + std::to_string(rate_hz) +
            ",encoding-name=L16,encoding-params=(string)2,channels=2";
  return caps + ",extmap-1=(string)urn:ietf:params:rtp-hdrext:ntp-64";
}

GstPadProbeReturn countLostPackets(GstPad*, GstPadProbeInfo* info, gpointer counter) {
  GstEvent* ev = GST_PAD_PROBE_INFO_EVENT(info);
  if (ev && GST_EVENT_TYPE(ev) == GST_EVENT_CUSTOM_DOWNSTREAM &&
      gst_event_has_name(ev, "GstRTPPacketLost"))
    static_cast<std::atomic<std::uint64_t>*>(counter)->fetch_add(1, std::memory_order_relaxed);
  return GST_PAD_PROBE_OK;
}

core::Result<GstPtr<GstElement>> parsePipeline(const std::string& description,
                                               std::string_view what) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(description.c_str(), &err);
  if (!p || err) {
    std::string msg = std::string(what) + ": " + (err ? err->message : "?");
    if (err) g_error_free(err);
    if (p) gst_object_unref(p);
    return core::Error{msg};
  }
  return GstPtr<GstElement>(p);
}

core::Status addNtp64Extension(GstElement* element) {
  GstRTPHeaderExtension* ext =
      gst_rtp_header_extension_create_from_uri("urn:ietf:params:rtp-hdrext:ntp-64");
  if (!ext) return core::Error{"GStreamer lacks the RTP NTP-64 header extension (rtphdrextntp64)"};
  gst_rtp_header_extension_set_id(ext, 1);
  g_object_set(ext, "every-packet", TRUE, nullptr);
  g_signal_emit_by_name(element, "add-extension", ext);
  gst_object_unref(ext);
  return {};
}

namespace {

struct SenderFilter {
  GInetAddress* address = nullptr;
  int port = 0;
  std::atomic<std::uint64_t>* dropped = nullptr;
};

void freeFilter(gpointer p) {
  auto* f = static_cast<SenderFilter*>(p);
  if (f->address) g_object_unref(f->address);
  delete f;  // owned by the probe (GDestroyNotify), created in filterSender
}

bool fromExpectedSender(const SenderFilter& f, GstBuffer* buffer) {
  GstNetAddressMeta* meta = gst_buffer_get_net_address_meta(buffer);
  if (!meta || !G_IS_INET_SOCKET_ADDRESS(meta->addr)) return false;
  auto* isa = G_INET_SOCKET_ADDRESS(meta->addr);
  if (f.port > 0 && g_inet_socket_address_get_port(isa) != f.port) return false;
  return g_inet_address_equal(g_inet_socket_address_get_address(isa), f.address);
}

GstPadProbeReturn filterProbe(GstPad*, GstPadProbeInfo* info, gpointer user) {
  auto* f = static_cast<SenderFilter*>(user);
  if (GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info); b && !fromExpectedSender(*f, b)) {
    f->dropped->fetch_add(1, std::memory_order_relaxed);
    return GST_PAD_PROBE_DROP;
  }
  return GST_PAD_PROBE_OK;
}

}  // namespace

void filterSender(GstPad* pad, const std::string& address, int port,
                  std::atomic<std::uint64_t>* dropped) {
  auto filter = std::make_unique<SenderFilter>();
  filter->address = g_inet_address_new_from_string(address.c_str());
  filter->port = port;
  filter->dropped = dropped;
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, filterProbe, filter.release(), freeFilter);
}

std::string takeBusError(GstElement* pipeline) {
  GstBus* bus = gst_element_get_bus(pipeline);
  std::string out;
  while (GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
    GError* err = nullptr;
    gchar* debug = nullptr;
    gst_message_parse_error(m, &err, &debug);
    if (out.empty())
      out = std::string(GST_OBJECT_NAME(GST_MESSAGE_SRC(m))) + ": " + (err ? err->message : "?");
    if (err) g_error_free(err);
    g_free(debug);
    gst_message_unref(m);
  }
  gst_object_unref(bus);
  return out;
}

GstElement* childByName(GstElement* pipeline, const char* name) {
  GstElement* e = gst_bin_get_by_name(GST_BIN(pipeline), name);
  if (e) gst_object_unref(e);  // the pipeline keeps its own reference
  return e;
}

}  // namespace periscope::network::detail
