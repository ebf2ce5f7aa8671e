# robotlink: the robot link (placeholder until robotlink1's kinematics merge; see protocols.cmake).
add_library(periscope_robotlink)
add_library(periscope::robotlink ALIAS periscope_robotlink)
target_include_directories(periscope_robotlink PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(periscope_robotlink PUBLIC periscope::core)
periscope_warnings(periscope_robotlink)

include(protocols.cmake)
