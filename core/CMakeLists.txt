# core: clock, pose types, telemetry, configuration, result type. Includes no other part.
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
)
add_library(periscope::core ALIAS periscope_core)
target_include_directories(periscope_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(periscope_core
  PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus
  PRIVATE Threads::Threads spdlog::spdlog)
periscope_warnings(periscope_core)
