# shaders: GLSL files, read at run time from a directory and embedded in the binary at build time.
set(PERISCOPE_SHADER_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/fullscreen.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/distortion.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/distortion_direct.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/distortion_mesh.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/distortion_mesh.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/sim_cell.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/yuyv_to_rgb.frag
  PARENT_SCOPE)
