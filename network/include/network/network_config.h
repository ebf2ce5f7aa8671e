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
// Resent packets (RTX, retransmission) take the RTP video ports too, on another SSRC.
// With transport = "srt" the RTP video rides one SRT connection between the same two RTP ports
// instead: the node listens on node_video_port (accepting only headset_address), the headset
// calls it from video_port. RTCP, audio and the clock stay as above.
#pragma once

#include <string>

#include "core/config.h"
#include "core/result.h"

namespace periscope::network {

// raw: RTP raw video (a LAN); jpeg: intra-only; h264: key frames on request.
enum class VideoCodec { kRaw, kJpeg, kH264 };
inline constexpr core::EnumNames<VideoCodec, 3> kVideoCodecNames{
    {{"raw", VideoCodec::kRaw}, {"jpeg", VideoCodec::kJpeg}, {"h264", VideoCodec::kH264}}};
// auto: a hardware H.264 encoder when one is installed, else x264; x264: always.
enum class H264Encoder { kAuto, kX264 };
inline constexpr core::EnumNames<H264Encoder, 2> kH264EncoderNames{
    {{"auto", H264Encoder::kAuto}, {"x264", H264Encoder::kX264}}};

// How an h264 stream recovers from a lost packet. key-frame: the headset keeps the last good
// frame up and asks for a key frame (RTCP PLI). intra-refresh (x264 only): the node never sends
// key frames but refreshes a column of macroblocks per frame, so a picture is whole again
// h264_key_interval_frames after a loss without any request; the headset drops the pictures the
// loss touched until then.
enum class H264Recovery { kKeyFrame, kIntraRefresh };
inline constexpr core::EnumNames<H264Recovery, 2> kH264RecoveryNames{
    {{"key-frame", H264Recovery::kKeyFrame}, {"intra-refresh", H264Recovery::kIntraRefresh}}};

// The microphone's RTP payload: off (video only), Opus (low-delay, 10 ms packets) or L16 (raw).
enum class AudioCodec { kOff, kOpus, kL16 };
inline constexpr core::EnumNames<AudioCodec, 3> kAudioCodecNames{
    {{"off", AudioCodec::kOff}, {"opus", AudioCodec::kOpus}, {"l16", AudioCodec::kL16}}};
// rtp: RTP over UDP; srt: RTP over SRT (retransmission within srt_latency_ms, AES encryption).
enum class Transport { kRtp, kSrt };
inline constexpr core::EnumNames<Transport, 2> kTransportNames{
    {{"rtp", Transport::kRtp}, {"srt", Transport::kSrt}}};

struct NetworkConfig {
  std::string headset_address = "127.0.0.1";
  int video_port = 5600;
  std::string node_address = "127.0.0.1";
  int node_video_port = 5610;
  int clock_port = 5620;
  // Media is accepted only from node_address, and (true) only from the node's own ports; false
  // accepts any port of node_address (a NAT or a relay in between rewrites ports).
  bool check_node_port = true;
  // Plain RTP (transport rtp, or any audio) with a non-loopback address is refused unless true.
  bool allow_plaintext = false;
  VideoCodec video_codec = VideoCodec::kH264;
  Transport transport = Transport::kRtp;
  int srt_latency_ms = 120;  // how long SRT may spend retransmitting (~4 round trips)
  // AES key passphrase (10-79 characters); the environment variable kSrtPassphraseEnv, when set,
  // takes its place. Never printed: the config binder shows it as "".
  std::string srt_passphrase;
  int jpeg_quality = 85;
  int h264_bitrate_kbps = 6000;
  int h264_key_interval_frames = 120;  // longest gap between key frames without a request
  H264Encoder h264_encoder = H264Encoder::kAuto;
  H264Recovery h264_recovery = H264Recovery::kKeyFrame;
  // Node: ULPFEC (RFC 5109) parity packets on the jpeg or h264 stream, as a percentage of its
  // media packets (0 = none; raw video never: its datagram rate is its limit). Each one lets the
  // headset rebuild one lost packet of the group it covers, without a round trip. The headset
  // always accepts them (payload type kFecPayloadType).
  int fec_percent = 20;
  // Headset: show concealed pictures after a loss. Off by default: a concealed picture is
  // partly an older frame's, so its capture time (and the reprojection built on it) would lie.
  bool h264_conceal_loss = false;
  // RTX (RFC 4588), RTP transport, jpeg and h264: the headset asks for each packet still missing
  // (RTCP NACK) and the node resends it from a history of its last rtx_history_ms, on its own
  // SSRC and payload type (kRtxPayloadType). Both sides must agree. A resend costs about one
  // round trip, not the key frame round trip an unrebuilt h264 loss costs; the headset's jitter
  // buffer then waits up to rtx_wait_ms for a missing packet, which costs nothing while none is
  // missing: a packet that follows the one before it is passed on at once. Never over SRT (it
  // resends by itself).
  bool retransmission = true;
  int rtx_history_ms = 500;  // node: how long a sent packet can still be resent
  // Headset: how long a missing packet is waited for when retransmission is on (the jitter
  // buffer's wait is the larger of this and jitter_buffer_ms). 200 ms lets a request be
  // repeated two or three times on the 30 +- 10 ms link the goals are measured on.
  int rtx_wait_ms = 200;
  // The largest RTP packet (UDP payload) the node sends. 0 = auto: the path MTU towards
  // headset_address, asked of the kernel once at start (loopback: 65507, Ethernet: 1472, jumbo
  // frames: 8972), or 1400 with a warning when it cannot be asked. SRT caps it at 1316.
  int mtu_bytes = 0;
  double jitter_buffer_ms = 10;  // headset: how long packets may wait for reordering
  double stall_ms = 200;         // headset: no frame for this long -> "stream stalled"

  // Audio: the node's [audio] input (the microphone) in its own rtpbin session (RTCP both
  // ways), capture times on the shared clock in the same NTP-64 extension as video.
  AudioCodec audio_codec = AudioCodec::kOpus;
  int audio_port = 5602;
  int node_audio_port = 5612;
  int audio_packet_ms = 10;  // audio per RTP packet (opus: 5, 10, 20, 40 or 60)
  int opus_bitrate_kbps = 128;
  double audio_jitter_buffer_ms = 10;  // headset: reorder wait, and bridge fill beyond one packet
  double audio_stall_ms = 100;         // headset: no audio for this long -> "stalled" (silence)
};

inline constexpr int kMinMtuBytes = 400;     // network.mtu_bytes, when not 0 (auto)
inline constexpr int kFecPayloadType = 122;  // ULPFEC packets on the video SSRC
// Resent packets (RTX) ride the node's RTX SSRC with these payload types: media (jpeg or
// h264) and parity.
inline constexpr int kRtxPayloadType = 97;
inline constexpr int kFecRtxPayloadType = 123;

inline constexpr const char* kSrtPassphraseEnv = "PERISCOPE_SRT_PASSPHRASE";

void bindNetworkConfig(core::ConfigBinder& b, NetworkConfig& c);
// Cross-field rules of [network], checked before anything starts: both addresses are numeric
// IPv4 or IPv6 literals (the media filter compares them as such), no two of the ports bound
// on one address (RTP, RTCP = RTP + 1, the clock) are the same, and with transport = "srt" a
// passphrase of 10-79 characters is set (the error never shows it); mtu_bytes is 0 (auto) or
// at least kMinMtuBytes; plain RTP (plaintextStreams) only on loopback unless allow_plaintext.
void validate(const NetworkConfig& c, core::ConfigErrors& errors);

// 127.0.0.0/8, ::1 or ::ffff:127.x.y.z (a numeric address; validate() checked the form).
bool isLoopbackAddress(const std::string& address);
// What rides plain RTP: "the video" (transport rtp), "the audio" (audio_codec not off, on
// either transport: SRT carries only the video), both, or "".
std::string plaintextStreams(const NetworkConfig& c);
// The start-time warning when allow_plaintext lets plain RTP off loopback; "" otherwise.
std::string plaintextWarning(const NetworkConfig& c);

}  // namespace periscope::network
