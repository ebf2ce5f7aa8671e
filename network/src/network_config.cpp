// network/network_config.cpp — keys, ranges and docs of the [network] section.
#include "network/network_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "network/src/gst_support.h"
#include "network/src/packet_size.h"
#include "network/src/srt_transport.h"

namespace periscope::network {

void bindNetworkConfig(core::ConfigBinder& b, NetworkConfig& c) {
  b.value("headset_address", c.headset_address,
          "The headset PC's address: the robot node sends media only here; the headset binds it");
  b.value("video_port", c.video_port, {0, 65534},
          "Headset UDP port for RTP video (RTCP on the next port); 0 = any free port");
  b.value("node_address", c.node_address,
          "The robot node's address: the headset accepts media only from here (others are "
          "dropped and counted); the node binds it");
  b.value("node_video_port", c.node_video_port, {0, 65534},
          "Node UDP port RTP video is sent from (RTCP from and to the next port)");
  b.value("clock_port", c.clock_port, {0, 65535},
          "Node UDP port of its network clock (GStreamer's net time protocol) the headset "
          "follows; it answers network.headset_address only");
  b.value("allow_plaintext", c.allow_plaintext,
          "Accept plain RTP (video with transport = rtp, and audio) to or from a non-loopback "
          "address: anyone on the path can watch, listen and inject; warned at start");
  b.value("check_node_port", c.check_node_port,
          "Accept media only from the node's own ports (false: any port of node_address, for a "
          "NAT or relay in between)");
  b.choice("video_codec", c.video_codec, kVideoCodecNames,
           "raw: RTP raw video (a LAN); jpeg: intra-only, robust; h264: x264 zerolatency or a "
           "hardware encoder, key frames on request (RTCP PLI)");
  b.choice("transport", c.transport, kTransportNames,
           "rtp: RTP over UDP; srt: RTP over SRT between the two RTP ports (retransmission, "
           "AES encryption with srt_passphrase; docs/network.md)");
  b.value("srt_latency_ms", c.srt_latency_ms, {20, 8000},
          "SRT: how long a packet may wait for retransmission, ms (about 4 round trips; the same "
          "on both sides)");
  b.secret("srt_passphrase", c.srt_passphrase,
           "SRT: AES passphrase, 10-79 characters, the same on both sides; the environment "
           "variable PERISCOPE_SRT_PASSPHRASE takes its place when set");
  b.value("jpeg_quality", c.jpeg_quality, {1, 100}, "JPEG quality");
  b.value("h264_bitrate_kbps", c.h264_bitrate_kbps, {100, 200000}, "H.264 bit rate, kbit/s");
  b.value("h264_key_interval_frames", c.h264_key_interval_frames, {1, 10000},
          "Longest run of frames between H.264 key frames when none is requested");
  b.choice("h264_encoder", c.h264_encoder, kH264EncoderNames,
           "auto: a hardware H.264 encoder element when one is installed, else x264; x264: always");
  b.choice("h264_recovery", c.h264_recovery, kH264RecoveryNames,
           "h264 after a lost packet: key-frame (the last good frame stays up until a requested "
           "key frame), intra-refresh (x264 only, both sides: no key frames; a refresh sweeps "
           "the picture every h264_key_interval_frames and the headset drops the pictures a "
           "loss reached, two sweeps; docs/network.md)");
  b.value("fec_percent", c.fec_percent, {0, 100},
          "Node, RTP transport: ULPFEC parity packets per 100 jpeg or h264 packets (0 = none; "
          "never over SRT, which resends); the headset "
          "rebuilds a lost packet from them without a round trip, at this much more bandwidth");
  b.value("h264_conceal_loss", c.h264_conceal_loss,
          "Headset, h264: after a loss show the decoder's concealed pictures (artifacts until the "
          "requested key frame, partly older frames' content under this frame's capture time) "
          "instead of keeping the last good frame up");
  b.value("retransmission", c.retransmission,
          "RTP transport, jpeg and h264, both sides: the headset asks (RTCP NACK) for packets "
          "still missing and the node resends them (RTX, RFC 4588); never over SRT, which "
          "resends by itself");
  b.value("rtx_history_ms", c.rtx_history_ms, {10, 10000},
          "Node, retransmission: how long a sent packet can still be resent, ms (at least "
          "rtx_wait_ms)");
  b.value("rtx_wait_ms", c.rtx_wait_ms, {10, 2000},
          "Headset, retransmission: how long a missing packet is waited for (its resend) before "
          "it counts as lost, ms; packets in order pass at once");
  b.value(
      "mtu_bytes", c.mtu_bytes, {0, detail::kMaxUdpPayloadBytes},
      "Node: largest RTP packet (UDP payload), bytes, 400-65507; 0 = auto: the path MTU towards "
      "headset_address less the IP and UDP headers (loopback 65507, Ethernet 1472, jumbo "
      "frames 8972), 1400 when the kernel cannot say; SRT caps it at 1316");
  b.value("jitter_buffer_ms", c.jitter_buffer_ms, {1, 2000},
          "Headset jitter buffer: how long a packet may wait for late or reordered ones, ms");
  b.value("stall_ms", c.stall_ms, {20, 10000},
          "Headset: no frame for this long shows \"stream stalled\" (the last frame stays up)");
  b.choice("audio_codec", c.audio_codec, kAudioCodecNames,
           "Robot node's microphone ([audio] input) to the headset: opus (lost packets concealed), "
           "l16 (uncompressed 16-bit PCM, lost packets silent), or off");
  b.value("audio_port", c.audio_port, {0, 65534},
          "Headset UDP port for RTP audio (RTCP on the next port); 0 = any free port");
  b.value("node_audio_port", c.node_audio_port, {0, 65534},
          "Node UDP port RTP audio is sent from (RTCP from and to the next port)");
  b.value("audio_packet_ms", c.audio_packet_ms, {5, 60},
          "Audio per RTP packet, ms (opus: 5, 10, 20, 40 or 60)");
  b.value("opus_bitrate_kbps", c.opus_bitrate_kbps, {6, 510}, "Opus bit rate, kbit/s");
  b.value("audio_jitter_buffer_ms", c.audio_jitter_buffer_ms, {1, 2000},
          "Headset audio jitter buffer: how long a packet may wait for late or reordered ones, "
          "and the bridge fill held beyond one packet and one output block, ms");
  b.value("audio_stall_ms", c.audio_stall_ms, {10, 10000},
          "Headset: no audio for this long puts the stream in \"stalled\" (silence until it "
          "returns)");
}

void validate(const NetworkConfig& c, core::ConfigErrors& errors) {
  for (const auto& [key, value] :
       {std::pair<const char*, const std::string&>{"network.headset_address", c.headset_address},
        {"network.node_address", c.node_address}}) {
    errors.require(detail::isNumericAddress(value), std::string(key) + " = '" + value + "'",
                   "not a numeric IPv4 or IPv6 address");
  }
  // Every fixed port each side binds, with the key that names it; 0 (a free port) never clashes.
  struct Bound {
    std::string address;
    int port;
    std::string what;
  };
  std::vector<Bound> bound;
  auto add = [&](const std::string& address, int port, const std::string& what) {
    if (port != 0) bound.push_back({address, port, what});
  };
  add(c.headset_address, c.video_port, "network.video_port");
  add(c.headset_address, c.video_port == 0 ? 0 : c.video_port + 1, "network.video_port + 1 (RTCP)");
  add(c.node_address, c.node_video_port, "network.node_video_port");
  add(c.node_address, c.node_video_port == 0 ? 0 : c.node_video_port + 1,
      "network.node_video_port + 1 (RTCP)");
  add(c.node_address, c.clock_port, "network.clock_port");
  if (c.audio_codec != AudioCodec::kOff) {
    add(c.headset_address, c.audio_port, "network.audio_port");
    add(c.headset_address, c.audio_port == 0 ? 0 : c.audio_port + 1,
        "network.audio_port + 1 (RTCP)");
    add(c.node_address, c.node_audio_port, "network.node_audio_port");
    add(c.node_address, c.node_audio_port == 0 ? 0 : c.node_audio_port + 1,
        "network.node_audio_port + 1 (RTCP)");
  }
  // Each port's first clash only: one line per port that must change.
  for (std::size_t j = 1; j < bound.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (bound[i].address != bound[j].address || bound[i].port != bound[j].port) continue;
      errors.add(
          bound[j].what.substr(0, bound[j].what.find(' ')),
          std::to_string(bound[j].port) + " is also " + bound[i].what + " on " + bound[i].address);
      break;
    }
  }
  // Intra refresh is an x264 setting; "auto" could pick a hardware encoder that ignores it.
  if (c.video_codec == VideoCodec::kH264 && c.h264_recovery == H264Recovery::kIntraRefresh)
    errors.require(c.h264_encoder == H264Encoder::kX264, "network.h264_encoder",
                   "must be 'x264' with network.h264_recovery = 'intra-refresh' (hardware encoders "
                   "here have no periodic intra refresh)");
  errors.require(c.mtu_bytes == 0 || c.mtu_bytes >= kMinMtuBytes, "network.mtu_bytes",
                 "must be 0 (auto: the path MTU) or " + std::to_string(kMinMtuBytes) + "-" +
                     std::to_string(detail::kMaxUdpPayloadBytes) + ", not " +
                     std::to_string(c.mtu_bytes));
  // The headset asks for a missing packet as long as its jitter buffer waits for it (the larger
  // of rtx_wait_ms and jitter_buffer_ms); the node must still have it by then.
  if (detail::usesRetransmission(c) &&
      c.rtx_history_ms < std::max<double>(c.rtx_wait_ms, c.jitter_buffer_ms))
    errors.add("network.rtx_history_ms",
               fmt::format("{} is shorter than the headset's wait for a missing packet ({} ms: "
                           "the larger of network.rtx_wait_ms and network.jitter_buffer_ms): "
                           "the headset would ask for packets the node no longer keeps",
                           c.rtx_history_ms, std::max<double>(c.rtx_wait_ms, c.jitter_buffer_ms)));
  if (c.transport == Transport::kSrt)
    if (auto passphrase = detail::srtPassphrase(c); !passphrase)
      errors.add("network.srt_passphrase", passphrase.error().message);
  if (!c.allow_plaintext) {
    const std::string what = plaintextStreams(c);
    for (const auto& [key, value] :
         {std::pair<const char*, const std::string&>{"network.headset_address", c.headset_address},
          {"network.node_address", c.node_address}}) {
      // A malformed address has its own error above.
      if (what.empty() || !detail::isNumericAddress(value) || isLoopbackAddress(value)) continue;
      errors.add(
          std::string(key) + " = '" + value + "'",
          "not loopback, and " + what +
              " would cross the network as plain RTP (unencrypted, "
              "unauthenticated): use network.transport = \"srt\" with "
              "network.srt_passphrase" +
              (c.audio_codec != AudioCodec::kOff ? " and network.audio_codec = \"off\"" : "") +
              ", or set network.allow_plaintext = true");
    }
  }
}

bool isLoopbackAddress(const std::string& address) {
  if (address.rfind("127.", 0) == 0 || address.rfind("::ffff:127.", 0) == 0) return true;
  return address == "::1";
}

std::string plaintextStreams(const NetworkConfig& c) {
  std::string out;
  if (c.transport == Transport::kRtp) out = "the video";
  if (c.audio_codec != AudioCodec::kOff) out += out.empty() ? "the audio" : " and the audio";
  return out;
}

std::string plaintextWarning(const NetworkConfig& c) {
  const std::string what = plaintextStreams(c);
  if (!c.allow_plaintext || what.empty() ||
      (isLoopbackAddress(c.headset_address) && isLoopbackAddress(c.node_address)))
    return "";
  return "network.allow_plaintext = true: " + what + " between " + c.node_address + " and " +
         c.headset_address +
         " cross the network as plain RTP: anyone on the path can watch, listen and inject";
}

}  // namespace periscope::network
