# robotlink: IRB140 kinematics, the safety limiter, the IRC5 protocols (RAPID socket in rapid/,
# EGM in egm/), the RobotLink interface with its factory, and the virtual controller
# (virtual_controller/).
add_library(periscope_robotlink STATIC
  src/irb140_kinematics.cpp
  src/safety_limiter.cpp
  src/robotlink_config.cpp
  src/robot_links.cpp
  src/socket_address.cpp
)
add_library(periscope::robotlink ALIAS periscope_robotlink)
target_include_directories(periscope_robotlink PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(robotlink periscope_robotlink)
target_link_libraries(periscope_robotlink
  PUBLIC periscope::core Eigen3::Eigen)
periscope_warnings(periscope_robotlink)

# IRC5 protocols and the virtual controller.
include(protocols.cmake)
