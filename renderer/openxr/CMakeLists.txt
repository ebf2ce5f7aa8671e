# renderer/openxr: an OpenXR session as a display (swapchain, frame loop, life-cycle, head pose).
if(NOT OPENXR_FOUND)
  message(FATAL_ERROR "PERISCOPE_WITH_OPENXR=ON but the OpenXR loader (pkg-config openxr) is "
                      "missing: install libopenxr-dev, or configure with -DPERISCOPE_WITH_OPENXR=OFF")
endif()
find_package(OpenGL REQUIRED COMPONENTS GLX)
# The display's files, one responsibility each, are listed in xr_handles.h.
add_library(periscope_renderer_openxr
  xr_session.cpp
  xr_instance.cpp
  xr_swapchain.cpp
  xr_frame_loop.cpp
  xr_hud_layer.cpp
  xr_actions.cpp
  xr_gl_binding.cpp
  xr_convert.cpp
  xr_result.cpp
  xr_eye_mapping.cpp
  xr_hud_quad.cpp
  xr_graphics.cpp
  xr_target.cpp)
add_library(periscope::renderer_openxr ALIAS periscope_renderer_openxr)
# Its public headers are renderer/include/renderer/xr_*.h; the xr_*.h here are its own.
periscope_internal_headers(renderer periscope_renderer_openxr)
target_link_libraries(periscope_renderer_openxr
  PUBLIC periscope::renderer periscope::core
  PRIVATE PkgConfig::OPENXR OpenGL::EGL OpenGL::OpenGL OpenGL::GLX GLEW::GLEW PkgConfig::GLFW3
          X11 spdlog::spdlog)
target_compile_definitions(periscope_renderer_openxr PUBLIC PERISCOPE_WITH_OPENXR=1)
periscope_warnings(periscope_renderer_openxr)
