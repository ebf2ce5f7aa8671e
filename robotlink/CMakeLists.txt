# robotlink: head pose sources, prediction, IRB140 kinematics, head-to-robot mapping, safety.
add_library(periscope_robotlink
  src/irb140_kinematics.cpp
)
add_library(periscope::robotlink ALIAS periscope_robotlink)
target_include_directories(periscope_robotlink PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(periscope_robotlink PUBLIC periscope::core Eigen3::Eigen)
periscope_warnings(periscope_robotlink)

# IRC5 protocols and the virtual controller (robotlink2).
include(protocols.cmake)
