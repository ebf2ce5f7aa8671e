# renderer: lens model, per-pixel mapping (CPU reference), GL contexts, distortion pass, timing.
add_subdirectory(${PROJECT_SOURCE_DIR}/shaders ${CMAKE_CURRENT_BINARY_DIR}/shaders)

find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(GLEW REQUIRED)
pkg_check_modules(GLFW3 REQUIRED IMPORTED_TARGET glfw3)

# Dear ImGui: the library from pkg-config (Debian libimgui-dev) or a plain find over the usual
# prefixes; its GLFW and OpenGL3 backends, which Debian ships as example sources only, are built
# here as third-party code (no Periscope warnings). PERISCOPE_IMGUI_BACKENDS_DIR points elsewhere.
pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
if(IMGUI_FOUND)
  set(imgui_target PkgConfig::IMGUI)
else()
  find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui REQUIRED)
  find_library(IMGUI_LIBRARY imgui REQUIRED)
  add_library(periscope_imgui_lib INTERFACE)
  target_include_directories(periscope_imgui_lib INTERFACE ${IMGUI_INCLUDE_DIR})
  target_link_libraries(periscope_imgui_lib INTERFACE ${IMGUI_LIBRARY})
  set(imgui_target periscope_imgui_lib)
endif()
set(PERISCOPE_IMGUI_BACKENDS_DIR "" CACHE PATH "Folder with imgui_impl_glfw.cpp and imgui_impl_opengl3.cpp")
find_path(IMGUI_BACKEND_SRC_DIR imgui_impl_opengl3.cpp
  HINTS ${PERISCOPE_IMGUI_BACKENDS_DIR}
  PATHS /usr/share/doc/libimgui-dev/examples/backends /usr/share/imgui/backends
        /usr/local/share/imgui/backends /usr/src/imgui/backends /usr/local/src/imgui/backends
        /opt/imgui/backends
  REQUIRED)
add_library(periscope_imgui_backends STATIC
  ${IMGUI_BACKEND_SRC_DIR}/imgui_impl_glfw.cpp
  ${IMGUI_BACKEND_SRC_DIR}/imgui_impl_opengl3.cpp)
find_path(IMGUI_BACKEND_INCLUDE_DIR imgui_impl_opengl3.h
  HINTS ${PERISCOPE_IMGUI_BACKENDS_DIR} ${IMGUI_BACKEND_SRC_DIR}
  PATH_SUFFIXES imgui/backends backends REQUIRED)
target_include_directories(periscope_imgui_backends PUBLIC ${IMGUI_BACKEND_INCLUDE_DIR})
target_link_libraries(periscope_imgui_backends PUBLIC ${imgui_target} PkgConfig::GLFW3 ${CMAKE_DL_LIBS})
set_target_properties(periscope_imgui_backends PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Every shader's text in one generated .cpp, so an installed binary needs no source tree.
set(embedded_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_shaders.cpp)
string(REPLACE ";" "|" shader_list "${PERISCOPE_SHADER_FILES}")
add_custom_command(
  OUTPUT ${embedded_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded_cpp} "-DSHADERS=${shader_list}"
          -P ${PROJECT_SOURCE_DIR}/shaders/embed_shaders.cmake
  DEPENDS ${PERISCOPE_SHADER_FILES} ${PROJECT_SOURCE_DIR}/shaders/embed_shaders.cmake
  COMMENT "Embedding shaders"
  VERBATIM)

add_library(periscope_renderer STATIC
  src/lens_model.cpp
  src/distortion_map.cpp
  src/image.cpp
  src/renderer_config.cpp
  src/shader_library.cpp
  src/gl_program.cpp
  src/headless_context.cpp
  src/distortion_renderer.cpp
  src/frame_timing.cpp
  src/window.cpp
  src/surface.cpp
  src/window_surface.cpp
  src/headless_surface.cpp
  src/display_clock.cpp
  src/surface_target.cpp
  src/frame_drawer.cpp
  src/offline_render.cpp
  src/hud.cpp
  src/hud_panel.cpp
  src/lens_tuning.cpp
  ${embedded_cpp}
)
add_library(periscope::renderer ALIAS periscope_renderer)
target_include_directories(periscope_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
periscope_internal_headers(renderer periscope_renderer)
target_link_libraries(periscope_renderer
  PUBLIC periscope::core
  PRIVATE OpenGL::OpenGL OpenGL::EGL GLEW::GLEW PkgConfig::GLFW3 periscope_imgui_backends
          # Its logging goes through the program's spdlog: without this, spdlog's headers compile
          # header-only here, with a registry (pattern, level, sinks) of the renderer's own.
          spdlog::spdlog)
if(PERISCOPE_WITH_OPENHMD)
  target_sources(periscope_renderer PRIVATE openhmd/openhmd_profile.cpp)
  target_link_libraries(periscope_renderer PRIVATE PkgConfig::OPENHMD)
else()
  target_sources(periscope_renderer PRIVATE openhmd/openhmd_profile_unavailable.cpp)
endif()
if(PERISCOPE_WITH_X11)
  target_sources(periscope_renderer PRIVATE x11/x11_screenshot.cpp)
  target_link_libraries(periscope_renderer PRIVATE PkgConfig::X11)
else()
  target_sources(periscope_renderer PRIVATE x11/x11_screenshot_unavailable.cpp)
endif()
target_compile_definitions(periscope_renderer PRIVATE
  PERISCOPE_SOURCE_SHADER_DIR="${PROJECT_SOURCE_DIR}/shaders")
periscope_warnings(periscope_renderer)

install(FILES ${PERISCOPE_SHADER_FILES} DESTINATION ${PERISCOPE_SHADER_INSTALL_DIR})

# OpenXR output (renderer/openxr/): built by default when the OpenXR loader is installed.
pkg_check_modules(OPENXR IMPORTED_TARGET openxr)
option(PERISCOPE_WITH_OPENXR "Build the OpenXR display (needs the OpenXR loader, libopenxr-dev)"
       ${OPENXR_FOUND})
if(PERISCOPE_WITH_OPENXR)
  add_subdirectory(openxr)
endif()
