# capture: stereo sources (uvc, pair, file, synthetic), the latest-frame mailbox, frame codes,
# recording and stereo calibration.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
# The recorder writes FFV1/Matroska itself, so every write's result is seen (OpenCV's
# VideoWriter::write returns nothing).
pkg_check_modules(CAPTURE_LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)

add_library(periscope_capture STATIC
  src/frame_mailbox.cpp
  src/threaded_source.cpp
  src/capture_config.cpp
  src/frame_code.cpp
  src/mat_frame.cpp
  src/yuyv.cpp
  src/open_source.cpp
  src/calibration_file.cpp
  src/recorder.cpp
  src/board_calibration.cpp
  src/media_input.cpp
  file/file_source.cpp
  uvc/uvc_source.cpp
  pair/pair_source.cpp
  synthetic/synthetic_source.cpp
)
add_library(periscope::capture ALIAS periscope_capture)
target_include_directories(periscope_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)  # internal headers shared by the backends
target_link_libraries(periscope_capture
  PUBLIC periscope::core
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d Threads::Threads
          PkgConfig::CAPTURE_LIBAV)
periscope_warnings(periscope_capture)
