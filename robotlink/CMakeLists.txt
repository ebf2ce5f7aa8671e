# robotlink: head pose sources, prediction, IRB140 kinematics, head-to-robot mapping, safety.
add_library(periscope_robotlink STATIC
  src/irb140_kinematics.cpp
  src/robotlink_config.cpp
  src/pose_source.cpp
  src/pose_predictor.cpp
  src/eval/head_motion_corpus.cpp
  src/eval/prediction_eval.cpp
  src/head_mapping.cpp
  src/safety_limiter.cpp
  src/log/pose_log.cpp
  src/log/log_pose_source.cpp
  src/synthetic/synthetic_head_motion.cpp
  src/synthetic/synthetic_pose_source.cpp
  src/openxr/openxr_pose_source.cpp
)
if(PERISCOPE_WITH_OPENHMD)
  target_sources(periscope_robotlink PRIVATE src/openhmd/openhmd_pose_source.cpp)
  target_link_libraries(periscope_robotlink PRIVATE PkgConfig::OPENHMD)
else()
  target_sources(periscope_robotlink PRIVATE src/openhmd/openhmd_unavailable.cpp)
endif()
add_library(periscope::robotlink ALIAS periscope_robotlink)
target_include_directories(periscope_robotlink PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(periscope_robotlink
  PUBLIC periscope::core Eigen3::Eigen)
periscope_warnings(periscope_robotlink)

# IRC5 protocols and the virtual controller (robotlink2).
include(protocols.cmake)
