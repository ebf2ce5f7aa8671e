# audio: stereo microphone passthrough (PortAudio), drift-compensating bridge, processing chain.
pkg_check_modules(PORTAUDIO REQUIRED IMPORTED_TARGET portaudio-2.0)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
# ALSA's own error handler routes its messages into Periscope's log (portaudio/pa_common.cpp).
pkg_check_modules(ALSA REQUIRED IMPORTED_TARGET alsa)

add_library(periscope_audio STATIC
  src/audio_config.cpp
  src/audio_reports.cpp
  src/biquad.cpp
  src/chain.cpp
  src/clock_bridge.cpp
  src/delay_estimate.cpp
  src/drift_controller.cpp
  src/failure_reports.cpp
  src/latency_search.cpp
  src/supervisor.cpp
  src/wav_process.cpp
  portaudio/pa_common.cpp
  portaudio/devices.cpp
  portaudio/pa_passthrough.cpp
  portaudio/pa_stream.cpp
  portaudio/pa_stream_passthrough.cpp
  portaudio/pa_capture.cpp
  portaudio/round_trip.cpp
)
if(PERISCOPE_WITH_JACK)
  target_sources(periscope_audio PRIVATE jack/jack_patch.cpp)
  target_link_libraries(periscope_audio PRIVATE PkgConfig::JACK)
else()
  target_sources(periscope_audio PRIVATE jack/jack_patch_unavailable.cpp)
endif()
add_library(periscope::audio ALIAS periscope_audio)
periscope_feature_definitions(periscope_audio)
target_include_directories(periscope_audio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(audio periscope_audio)
target_link_libraries(periscope_audio
  PUBLIC periscope::core
  PRIVATE PkgConfig::PORTAUDIO PkgConfig::SNDFILE PkgConfig::SAMPLERATE PkgConfig::ALSA
          Threads::Threads spdlog::spdlog)
periscope_warnings(periscope_audio)
