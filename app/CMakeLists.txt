# app: the `periscope` binary; the only place that wires parts together.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/version.h @ONLY)

add_library(periscope_app_lib STATIC
  src/app_config.cpp
  src/command_context.cpp
  src/cmd_config.cpp
  src/cmd_record_pose.cpp
  src/cmd_analyze.cpp
  src/cmd_record.cpp
  src/cmd_calibrate.cpp
  src/cmd_render.cpp
  src/cmd_audio.cpp
  src/cmd_sim_robot.cpp
  src/cmd_run.cpp
  src/cmd_estop.cpp
  src/cmd_export.cpp
  src/cmd_runs.cpp
  src/run_config.cpp
  src/run/render_loop.cpp
  src/run/target_wiring.cpp
  src/run/loop_summary.cpp
  src/run/input_wiring.cpp
  src/run/enable_wiring.cpp
  src/run/run_session.cpp
  src/run/run_summary.cpp
  src/cmd_experiment.cpp
  src/cmd_predict.cpp
  src/cmd_robot_node.cpp
  src/node_virtual_cell.cpp
  src/camera_registry.cpp
  src/experiment/experiment_runner.cpp
)
# Only OpenCV core: image and video files go through capture/media_io.h (the media back end).
find_package(OpenCV REQUIRED COMPONENTS core)
# "app/..." headers resolve through a link to this folder alone, so users of periscope_app_lib
# (tests, benchmarks) cannot reach into other parts' src/ through the repository root.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/include)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/include/app SYMBOLIC)
target_include_directories(periscope_app_lib PUBLIC
  ${CMAKE_CURRENT_BINARY_DIR}/include ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(periscope_app_lib PUBLIC periscope::core periscope::robotlink periscope::tracking periscope::teleop periscope::simcell periscope::capture periscope::renderer periscope::audio periscope::network periscope::analysis CLI11::CLI11 spdlog::spdlog
  PRIVATE opencv_core)
if(PERISCOPE_WITH_OPENXR)
  target_link_libraries(periscope_app_lib PUBLIC periscope::renderer_openxr)
endif()
periscope_warnings(periscope_app_lib)
# GL, GLEW and GLFW stay behind renderer's API (renderer/surface.h); the includes are checked by
# the app_has_no_gl_includes test (cmake/check_no_gl_includes.cmake).
get_target_property(app_link_libraries periscope_app_lib LINK_LIBRARIES)
foreach(lib IN LISTS app_link_libraries)
  if(lib MATCHES "^(GLEW::|glfw|OpenGL::|PkgConfig::GLFW3|PkgConfig::EGL)")
    message(FATAL_ERROR "periscope_app_lib links ${lib}: app/ reaches GL only through renderer")
  endif()
endforeach()

add_executable(periscope main.cpp)
target_link_libraries(periscope PRIVATE periscope_app_lib)
# Only the libraries the binary calls are loaded at start-up (docs/benchmarks.md).
target_link_options(periscope PRIVATE LINKER:--as-needed)
periscope_warnings(periscope)

# The binary carries its shaders (renderer/); the installed copies are for renderer.shader_dir.
install(TARGETS periscope RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/periscope.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/periscope)
