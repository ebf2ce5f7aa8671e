# simcell: the simulated robot cell — its scene, the virtual stereo camera (a CPU ray caster in
# src/, the GL renderer in gl/) and the camera source that films the cell from the arm's pose.
# The camera is a core::StereoSource (core/stereo_source.h); capture is linked privately, only for
# the frame code each frame carries, as a real camera's frames do.
find_package(GLEW REQUIRED)
find_package(OpenGL REQUIRED)
add_library(periscope_simcell STATIC
  src/scene.cpp
  src/virtual_camera.cpp
  src/virtual_camera_source.cpp
  gl/gl_virtual_camera.cpp
)
add_library(periscope::simcell ALIAS periscope_simcell)
target_include_directories(periscope_simcell PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(simcell periscope_simcell)
target_link_libraries(periscope_simcell
  PUBLIC periscope::core periscope::renderer Eigen3::Eigen
  PRIVATE periscope::capture GLEW::GLEW OpenGL::GL spdlog::spdlog Threads::Threads)
periscope_warnings(periscope_simcell)
