// network/network_source.cpp — opening the network camera (GStreamer elements, ports, the
// node's clock), and starting and stopping its delivery thread (the file map:
// network/src/network_source_impl.h).
#include "network/network_source.h"

#include <fmt/format.h>

#include <thread>

#include "network/src/gst_support.h"
#include "network/src/network_source_impl.h"
#include "network/src/srt_transport.h"

namespace periscope::network {

core::Result<std::unique_ptr<NetworkSource>> NetworkSource::open(const NetworkConfig& config,
                                                                 int raw_width_px,
                                                                 int raw_height_px,
                                                                 core::TelemetryStream* telemetry) {
  if (auto st = detail::ensureGstreamer({"rtpbin", "udpsrc", "udpsink", "appsink", "videoconvert",
                                         "rtpvrawdepay", "rtpjpegdepay", "jpegdec", "rtph264depay",
                                         "avdec_h264", "rtpulpfecdec"});
      !st)
    return st.error();
  if (detail::usesRetransmission(config))
    if (auto st = detail::ensureGstreamer({"rtprtxreceive"}); !st) return st.error();
  std::string srt_passphrase;
  if (config.transport == Transport::kSrt) {
    if (auto st = detail::ensureGstreamer({"srtsrc"}); !st) return st.error();
    auto passphrase = detail::srtPassphrase(config);
    if (!passphrase) return passphrase.error();
    srt_passphrase = std::move(*passphrase);
  }
  if (!detail::isNumericAddress(config.node_address))
    return core::Error{"network.node_address = '" + config.node_address +
                       "': not a numeric IP address"};
  std::unique_ptr<NetworkSource> s(new NetworkSource());
  s->impl_ = std::make_unique<Impl>();
  Impl& m = *s->impl_;
  m.config = config;
  m.raw_width_px = raw_width_px;
  m.raw_height_px = raw_height_px;
  m.telemetry = telemetry;
  auto pair = detail::bindRtpAndRtcp(config.headset_address, config.video_port,
                                     config.transport == Transport::kSrt,
                                     "network.headset_address/video_port");
  if (!pair) return pair.error();
  m.video_port = pair->rtp_port;
  m.sockets = std::move(pair->sockets);
  m.srt_passphrase = std::move(srt_passphrase);
  auto clock = NodeClockFollower::start(config.node_address, config.clock_port);
  if (!clock) return clock.error();
  m.clock = std::move(*clock);
  m.name =
      fmt::format("network ({}{} from {})", core::enumName(kVideoCodecNames, config.video_codec),
                  config.transport == Transport::kSrt ? " over SRT" : "", config.node_address);
  return s;
}

NetworkSource::~NetworkSource() {
  stop();
}

void NetworkSource::start(core::FrameMailbox& out) {
  Impl& m = *impl_;
  if (m.thread.joinable()) return;
  m.stop.store(false);
  m.setState(core::SourceState::kConnecting, "waiting for the node's clock and first frame");
  m.thread = std::thread([&m, &out] { m.run(out); });
}

void NetworkSource::stop() noexcept {
  Impl& m = *impl_;
  if (!m.thread.joinable()) return;
  m.stop.store(true);
  m.thread.join();
  if (m.pipeline) gst_element_set_state(m.pipeline.get(), GST_STATE_NULL);
  m.pipeline.reset();
  m.setState(core::SourceState::kStopped, {});
}

}  // namespace periscope::network
