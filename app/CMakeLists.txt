# app: the `periscope` binary; the only place that wires parts together.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/version.h @ONLY)

add_library(periscope_app_lib STATIC
  app_config.cpp
  cmd_config.cpp
  cmd_record_pose.cpp
  cmd_sim_robot.cpp
)
target_include_directories(periscope_app_lib PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(periscope_app_lib PUBLIC periscope::core periscope::robotlink CLI11::CLI11 spdlog::spdlog)
periscope_warnings(periscope_app_lib)

add_executable(periscope main.cpp)
target_link_libraries(periscope PRIVATE periscope_app_lib)
periscope_warnings(periscope)

install(TARGETS periscope RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/periscope.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/periscope)
