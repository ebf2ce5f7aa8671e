# app: the `periscope` binary; the only place that wires parts together.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/version.h @ONLY)

add_library(periscope_app_lib STATIC
  app_config.cpp
  cmd_config.cpp
  sim_cell/scene.cpp
  sim_cell/virtual_camera.cpp
  sim_cell/gl_virtual_camera.cpp
  cmd_record_pose.cpp
  cmd_analyze.cpp
  cmd_record.cpp
  cmd_calibrate.cpp
  cmd_render.cpp
  cmd_audio.cpp
  cmd_sim_robot.cpp
  cmd_run.cpp
  cmd_estop.cpp
  run/run_config.cpp
  run/robot_loop.cpp
  run/feedback_loop.cpp
  run/virtual_camera_source.cpp
  run/render_loop.cpp
  run/operator_input.cpp
  $<$<BOOL:${PERISCOPE_WITH_OPENXR}>:run/openxr_render_loop.cpp>
  run/run_session.cpp
  run/run_summary.cpp
  run/run_folder.cpp
  cmd_experiment.cpp
  cmd_predict.cpp
  cmd_robot_node.cpp
  experiment/experiment_grid.cpp
  experiment/experiment_runner.cpp
)
# Only OpenCV core: image and video files go through capture/media_io.h (the media back end).
find_package(OpenCV REQUIRED COMPONENTS core)
# "app/..." headers resolve through a link to this folder alone, so users of periscope_app_lib
# (tests, benchmarks) cannot reach into other parts' src/ through the repository root.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/include)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/include/app SYMBOLIC)
target_include_directories(periscope_app_lib PUBLIC
  ${CMAKE_CURRENT_BINARY_DIR}/include ${CMAKE_CURRENT_BINARY_DIR}/generated)
find_package(GLEW REQUIRED)
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED)
target_link_libraries(periscope_app_lib PRIVATE GLEW::GLEW glfw OpenGL::GL)
if(PERISCOPE_WITH_X11)  # the e-stop key watcher's own X connection
  target_link_libraries(periscope_app_lib PRIVATE PkgConfig::X11)
endif()
periscope_feature_definitions(periscope_app_lib)
target_link_libraries(periscope_app_lib PUBLIC periscope::core periscope::robotlink periscope::capture periscope::renderer periscope::audio periscope::network periscope::analysis CLI11::CLI11 spdlog::spdlog
  PRIVATE opencv_core)
if(PERISCOPE_WITH_OPENXR)
  target_link_libraries(periscope_app_lib PUBLIC periscope::renderer_openxr)
endif()
periscope_warnings(periscope_app_lib)

add_executable(periscope main.cpp)
target_link_libraries(periscope PRIVATE periscope_app_lib)
# Only the libraries the binary calls are loaded at start-up (docs/benchmarks.md).
target_link_options(periscope PRIVATE LINKER:--as-needed)
periscope_warnings(periscope)

# The binary carries its shaders (renderer/); the installed copies are for renderer.shader_dir.
install(TARGETS periscope RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/periscope.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/periscope)
