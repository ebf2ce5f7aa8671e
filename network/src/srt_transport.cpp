// network/src/srt_transport.cpp — srtsink/srtsrc set up by property (never through a pipeline
// description, which GStreamer logs), the listener's caller check and SRT's bus warnings.
#include "network/src/srt_transport.h"

#include <gio/gio.h>

#include <algorithm>
#include <cstdlib>
#include <memory>

#include "network/src/packet_size.h"

namespace periscope::network::detail {
namespace {

std::string srtUri(const std::string& address, int port, const char* mode) {
  const bool v6 = address.find(':') != std::string::npos;
  return std::string("srt://") + (v6 ? "[" + address + "]" : address) + ":" + std::to_string(port) +
         "?mode=" + mode;
}

void setCommon(GstElement* e, const NetworkConfig& c, const std::string& passphrase) {
  g_object_set(e, "latency", c.srt_latency_ms, "passphrase", passphrase.c_str(), nullptr);
  gst_util_set_object_arg(G_OBJECT(e), "pbkeylen", "16");  // AES-128
}

struct CallerCheck {
  GInetAddress* address = nullptr;
  int port = 0;  // 0: any port of address
  std::atomic<std::uint64_t>* refused = nullptr;
};

void freeCallerCheck(gpointer p, GClosure*) {
  auto* check = static_cast<CallerCheck*>(p);
  if (check->address) g_object_unref(check->address);
  delete check;  // created in configureSrtListener, owned by the signal handler
}

gboolean callerConnecting(GstElement*, GSocketAddress* peer, gchar*, gpointer user) {
  const auto* check = static_cast<const CallerCheck*>(user);
  bool ok = peer && G_IS_INET_SOCKET_ADDRESS(peer);
  if (ok) {
    auto* isa = G_INET_SOCKET_ADDRESS(peer);
    ok = g_inet_address_equal(g_inet_socket_address_get_address(isa), check->address) &&
         (check->port == 0 || g_inet_socket_address_get_port(isa) == check->port);
  }
  if (!ok) check->refused->fetch_add(1, std::memory_order_relaxed);
  return ok ? TRUE : FALSE;
}

}  // namespace

int rtpMtuBytes(const NetworkConfig& c) {
  // The payloader's MTU leaves out what is added after it splits the frame (the NTP-64 header
  // extension; over UDP also a parity packet's headers): an SRT message over 1316 bytes is not
  // sent at all, and a UDP datagram over the path MTU is fragmented.
  return c.transport == Transport::kSrt
             ? std::min(c.mtu_bytes, kSrtPayloadBytes) - kNtp64ExtensionBytes
             : c.mtu_bytes - kRtpGrowthBytes;
}

core::Result<RtpPorts> bindRtpAndRtcp(const std::string& address, int port, bool srt,
                                      const char* what) {
  RtpPorts out;
  if (srt && port != 0) {
    auto rtcp = bindUdpSocket(address, port + 1, what);
    if (!rtcp) return rtcp.error();
    out.sockets.rtcp = std::move(*rtcp);
    out.rtp_port = port;
    return out;
  }
  auto pair = bindUdpPair(address, port, what);
  if (!pair) return pair.error();
  out.rtp_port = localPort(pair->rtp.get());
  out.sockets = std::move(*pair);
  if (srt) out.sockets.rtp.reset();  // the pair only proved both ports were free
  return out;
}

core::Result<std::string> srtPassphrase(const NetworkConfig& c) {
  const char* env = std::getenv(kSrtPassphraseEnv);
  const bool from_env = env && *env;
  std::string passphrase = from_env ? std::string(env) : c.srt_passphrase;
  const std::string source =
      from_env ? std::string(kSrtPassphraseEnv) : std::string("network.srt_passphrase");
  if (passphrase.empty())
    return core::Error{std::string("network.transport = 'srt' needs a passphrase: set ") +
                       kSrtPassphraseEnv + " or network.srt_passphrase (10-79 characters)"};
  if (passphrase.size() < 10 || passphrase.size() > 79)
    return core::Error{source + ": the SRT passphrase has " + std::to_string(passphrase.size()) +
                       " characters; it needs 10-79"};
  return passphrase;
}

void quietSrtDebugLog() {
  GSList* all = gst_debug_get_all_categories();
  for (GSList* l = all; l; l = l->next) {
    auto* cat = static_cast<GstDebugCategory*>(l->data);
    const std::string name = gst_debug_category_get_name(cat);
    if (name.rfind("srt", 0) == 0 && gst_debug_category_get_threshold(cat) > GST_LEVEL_INFO)
      gst_debug_category_set_threshold(cat, GST_LEVEL_INFO);
  }
  g_slist_free(all);
}

void configureSrtListener(GstElement* srtsink, const NetworkConfig& c, int port,
                          const std::string& passphrase, std::atomic<std::uint64_t>* refused) {
  g_object_set(srtsink, "uri", srtUri(c.node_address, port, "listener").c_str(), "localaddress",
               c.node_address.c_str(), "localport", port, "wait-for-connection", FALSE,
               // GStreamer 1.22 asks "caller-connecting" only with this set (its
               // documented default, true, is not what the element starts with).
               "authentication", TRUE, nullptr);
  setCommon(srtsink, c, passphrase);
  auto check = std::make_unique<CallerCheck>();
  check->address = g_inet_address_new_from_string(c.headset_address.c_str());
  check->port = c.check_node_port ? c.video_port : 0;
  check->refused = refused;
  g_signal_connect_data(srtsink, "caller-connecting", G_CALLBACK(callerConnecting), check.release(),
                        freeCallerCheck, GConnectFlags(0));
}

void configureSrtCaller(GstElement* srtsrc, const NetworkConfig& c, int local_port,
                        const std::string& passphrase) {
  g_object_set(srtsrc, "uri", srtUri(c.node_address, c.node_video_port, "caller").c_str(),
               "localaddress", c.headset_address.c_str(), "localport", local_port, nullptr);
  setCommon(srtsrc, c, passphrase);
}

std::string takeSrtWarning(GstElement* pipeline) {
  GstBus* bus = gst_element_get_bus(pipeline);
  std::string out;
  while (GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_WARNING)) {
    GError* err = nullptr;
    gchar* debug = nullptr;
    gst_message_parse_warning(m, &err, &debug);
    const std::string text = err ? err->message : "";
    GstElementFactory* factory = GST_IS_ELEMENT(GST_MESSAGE_SRC(m))
                                     ? gst_element_get_factory(GST_ELEMENT(GST_MESSAGE_SRC(m)))
                                     : nullptr;
    const std::string kind = factory ? gst_plugin_feature_get_name(factory) : "";
    if (kind.rfind("srt", 0) == 0) {
      if (text.find("passphrase") != std::string::npos)
        out = std::string("SRT: the node refused the connection: wrong passphrase (") +
              kSrtPassphraseEnv + " or network.srt_passphrase must be the same on both sides)";
      else
        out = "SRT: " + text;
    }
    if (err) g_error_free(err);
    g_free(debug);
    gst_message_unref(m);
  }
  gst_object_unref(bus);
  return out;
}

}  // namespace periscope::network::detail
