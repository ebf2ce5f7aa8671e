# tracking: head pose sources (synthetic/, log/, openhmd/, openxr/), the pose predictor, and the
# prediction evaluation on the head-motion corpus (eval/).
add_library(periscope_tracking STATIC
  src/tracking_config.cpp
  src/pose_source.cpp
  src/pose_predictor.cpp
  eval/head_motion_corpus.cpp
  eval/prediction_eval.cpp
  log/pose_log.cpp
  log/pose_recording.cpp
  log/log_pose_source.cpp
  synthetic/synthetic_head_motion.cpp
  synthetic/synthetic_pose_source.cpp
  openxr/openxr_pose_source.cpp
)
if(PERISCOPE_WITH_OPENHMD)
  target_sources(periscope_tracking PRIVATE openhmd/openhmd_pose_source.cpp)
  target_link_libraries(periscope_tracking PRIVATE PkgConfig::OPENHMD)
else()
  target_sources(periscope_tracking PRIVATE openhmd/openhmd_unavailable.cpp)
endif()
add_library(periscope::tracking ALIAS periscope_tracking)
target_include_directories(periscope_tracking PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(tracking periscope_tracking)
target_link_libraries(periscope_tracking PUBLIC periscope::core Eigen3::Eigen)
periscope_warnings(periscope_tracking)
