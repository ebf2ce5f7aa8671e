# network: the robot node's streaming (GStreamer RTP/rtpbin), the headset's network camera
# source and the shared clock. The only part linked to GStreamer.
pkg_check_modules(GSTREAMER REQUIRED IMPORTED_TARGET
  gstreamer-1.0 gstreamer-app-1.0 gstreamer-video-1.0 gstreamer-rtp-1.0 gstreamer-net-1.0
  gio-2.0)
# The network camera is a core::StereoSource and the network audio source a core::StreamInput
# (core/stereo_source.h, core/stream_input.h): the contracts live in core, so network links
# neither capture nor audio for them; it links audio for the microphone the node streams.

add_library(periscope_network STATIC
  src/network_config.cpp
  src/gst_support.cpp
  src/shared_clock.cpp
  src/video_sender.cpp
  src/network_source.cpp
  src/network_source_status.cpp
  src/network_source_pipeline.cpp
  src/network_source_delivery.cpp
  src/loss_books.cpp
  src/raw_frame_guard.cpp
  src/audio_sender.cpp
  src/network_audio_source.cpp
  src/microphone_streamer.cpp
  src/srt_transport.cpp
  src/packet_size.cpp
  src/rtcp_pacing.cpp
)
add_library(periscope::network ALIAS periscope_network)
target_include_directories(periscope_network PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(network periscope_network)
target_link_libraries(periscope_network
  PUBLIC periscope::core periscope::audio
  PRIVATE PkgConfig::GSTREAMER spdlog::spdlog Threads::Threads)
periscope_warnings(periscope_network)
