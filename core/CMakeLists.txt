# core: clock, pose types, telemetry, configuration, result type, and the contracts the parts
# that provide a camera or an audio input implement (StereoSource, FrameMailbox, StreamInput).
# Includes no other part.
add_library(periscope_core STATIC
  src/clock.cpp
  src/pose.cpp
  src/telemetry.cpp
  src/config.cpp
  src/config_edit.cpp
  src/stop_signal.cpp
  src/camera_model.cpp
  src/stereo_frame.cpp
  src/pose_history.cpp
  src/backend_library.cpp
  src/realtime_thread.cpp
  src/csv_sink.cpp
  src/mcap/crc32.cpp
  src/mcap/mcap_records.cpp
  src/mcap/chunk_builder.cpp
  src/mcap/output_file.cpp
  src/mcap/mcap_writer.cpp
  src/mcap/mcap_reader.cpp
  src/mcap/telemetry_schemas.cpp
  src/mcap/telemetry_messages.cpp
  src/mcap/mcap_sink.cpp
  src/mcap/mcap_repair.cpp
  src/mcap/mcap_sizes.cpp
  src/mcap/mcap_parts.cpp
  src/telemetry_log.cpp
  src/run_folder.cpp
  src/runs_folder.cpp
  src/stereo_source.cpp
  src/frame_mailbox.cpp
  src/stream_input.cpp
)
add_library(periscope::core ALIAS periscope_core)
target_include_directories(periscope_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(core periscope_core)
target_link_libraries(periscope_core
  PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus
  PRIVATE Threads::Threads spdlog::spdlog)
periscope_warnings(periscope_core)

# Telemetry message types (core/proto/, embedded as a FileDescriptorSet), protobuf's dynamic
# messages, and the libraries that compress and check MCAP chunks.
include(proto/telemetry_schemas.cmake)
target_sources(periscope_core PRIVATE ${PERISCOPE_TELEMETRY_SCHEMAS_CPP})
find_package(Protobuf REQUIRED)  # dynamic messages from the embedded schemas
find_package(ZLIB REQUIRED)  # CRC32
find_package(zstd REQUIRED)  # chunk compression
target_link_libraries(periscope_core PRIVATE protobuf::libprotobuf ZLIB::ZLIB zstd::libzstd_shared)

# Position-independent, so back-end modules (capture's media back end) can link it too.
set_target_properties(periscope_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Back ends live in <prefix>/<libdir>/periscope; the binary finds them relative to its own folder
# (<prefix>/<bindir>), which holds in the build tree too (PERISCOPE_BACKEND_BUILD_DIR).
file(RELATIVE_PATH backend_dir_from_bindir "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}"
     "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/periscope")
set(PERISCOPE_BACKEND_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/periscope" PARENT_SCOPE)
# Every program of the build sits one folder below the build root (app/, tests/, bench/).
cmake_path(ABSOLUTE_PATH backend_dir_from_bindir BASE_DIRECTORY "${PROJECT_BINARY_DIR}/app"
           NORMALIZE OUTPUT_VARIABLE backend_build_dir)
set(PERISCOPE_BACKEND_BUILD_DIR "${backend_build_dir}" PARENT_SCOPE)
target_compile_definitions(periscope_core PRIVATE
  PERISCOPE_BACKEND_DIR_FROM_BINDIR="${backend_dir_from_bindir}")
target_link_libraries(periscope_core PRIVATE ${CMAKE_DL_LIBS})
