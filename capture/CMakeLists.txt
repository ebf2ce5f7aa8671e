# capture: stereo sources (uvc, pair, file, synthetic), the latest-frame mailbox, frame codes,
# recording and stereo calibration.
#
# Three targets, so that the program never links OpenCV's videoio/imgcodecs or FFmpeg (whose
# dependency trees dominate start-up, docs/benchmarks.md):
#   periscope_capture_base  what both sides share: capture thread, frame copies, media checks
#   periscope_capture       the part's API; the file and uvc sources, the recorder and
#                           media_io.h forward to the media back end, loaded on first use
#   periscope_media         libperiscope_media.so, the media back end (docs/backends.md)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
# The recorder writes FFV1/Matroska itself, so every write's result is seen (OpenCV's
# VideoWriter::write returns nothing).
pkg_check_modules(CAPTURE_LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)

add_library(periscope_capture_base STATIC
  src/threaded_source.cpp
  src/capture_config.cpp
  src/mat_frame.cpp
  src/yuyv.cpp
  src/media_input.cpp
  file/timestamps_path.cpp
)
set_target_properties(periscope_capture_base PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(periscope_capture_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(capture periscope_capture_base)
target_link_libraries(periscope_capture_base
  PUBLIC periscope::core opencv_core
  PRIVATE opencv_imgproc Threads::Threads)
periscope_warnings(periscope_capture_base)

# Project version for the media back end's build stamp (media_backend.h).
set(capture_stamp "PERISCOPE_CAPTURE_BUILD_STAMP=\"${PROJECT_VERSION}\"")

add_library(periscope_media MODULE
  src/media_backend_entry.cpp
  src/media_io_opencv.cpp
  src/recorder.cpp
  file/file_source.cpp
  uvc/uvc_source.cpp
)
periscope_internal_headers(capture periscope_media)
target_compile_definitions(periscope_media PRIVATE ${capture_stamp})
# Only the entry point is exported; the module's copies of core and capture_base stay private,
# so nothing in it binds to (or is bound by) the program's own copies.
set_target_properties(periscope_media PROPERTIES
  OUTPUT_NAME periscope_media
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${PERISCOPE_BACKEND_BUILD_DIR})
target_link_options(periscope_media PRIVATE LINKER:--exclude-libs,ALL LINKER:--as-needed)
if(NOT PERISCOPE_SANITIZE)  # a sanitizer's runtime symbols come from the program
  target_link_options(periscope_media PRIVATE LINKER:--no-undefined)
endif()
target_link_libraries(periscope_media PRIVATE
  periscope_capture_base opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
  PkgConfig::CAPTURE_LIBAV Threads::Threads)
periscope_warnings(periscope_media)
install(TARGETS periscope_media LIBRARY DESTINATION ${PERISCOPE_BACKEND_INSTALL_DIR})

add_library(periscope_capture STATIC
  src/open_source.cpp
  src/calibration_file.cpp
  src/frame_code.cpp
  src/board_calibration.cpp
  src/frame_files.cpp
  src/calibration_session.cpp
  src/record_session.cpp
  src/media_backend.cpp
  pair/pair_source.cpp
  synthetic/synthetic_source.cpp
)
add_library(periscope::capture ALIAS periscope_capture)
target_include_directories(periscope_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(capture periscope_capture)
target_compile_definitions(periscope_capture PRIVATE ${capture_stamp})
target_link_libraries(periscope_capture
  PUBLIC periscope_capture_base
  PRIVATE opencv_core opencv_imgproc opencv_calib3d Threads::Threads)
# Whatever links capture can load the back end: it is built before them.
add_dependencies(periscope_capture periscope_media)
periscope_warnings(periscope_capture)
