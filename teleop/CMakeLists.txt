# teleop: the teleoperation loop of `periscope run` — the pose loop (head pose -> predictor ->
# head-to-robot mapping -> safety limiter -> link), the feedback loop (arm feedback -> camera pose
# history), the operator's commands and stop inputs, and the frames.csv record.
add_library(periscope_teleop STATIC
  src/mapping_config.cpp
  src/head_mapping.cpp
  src/head_tracker.cpp
  src/robot_loop.cpp
  src/view_solver.cpp
  src/status_text.cpp
  src/display_loop.cpp
  src/feedback_loop.cpp
  src/operator_input.cpp
  src/estop_socket.cpp
  src/enable_config.cpp
  src/enable_input.cpp
)
add_library(periscope::teleop ALIAS periscope_teleop)
target_include_directories(periscope_teleop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(teleop periscope_teleop)
# The mapping solves the arm's inverse kinematics (robotlink/irb140_kinematics.h) to know a head
# pose is reachable; the pose loop reads a tracking::PoseSource and drives a robotlink::RobotLink;
# the view solver uploads each camera frame to the display's renderer::FrameDrawer.
target_link_libraries(periscope_teleop
  PUBLIC periscope::core periscope::tracking periscope::robotlink periscope::renderer Eigen3::Eigen
  PRIVATE spdlog::spdlog Threads::Threads)
if(PERISCOPE_WITH_X11)  # the e-stop key watcher's own X connection
  target_link_libraries(periscope_teleop PRIVATE PkgConfig::X11)
endif()
periscope_feature_definitions(periscope_teleop)
periscope_warnings(periscope_teleop)
