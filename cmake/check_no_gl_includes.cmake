# cmake/check_no_gl_includes.cmake — fails when a source under DIR includes a GL, GLEW, GLFW or
# EGL header: app/ only wires parts, and every GL call sits behind renderer's API
# (renderer/surface.h, docs/architecture.md).
# usage: cmake -DDIR=<folder> -P check_no_gl_includes.cmake
if(NOT DIR OR NOT IS_DIRECTORY "${DIR}")
  message(FATAL_ERROR "check_no_gl_includes: DIR='${DIR}' is not a folder")
endif()
file(GLOB_RECURSE sources "${DIR}/*.h" "${DIR}/*.hpp" "${DIR}/*.cpp" "${DIR}/*.cc" "${DIR}/*.in")
set(offending "")
set(pattern "^[ \t]*#[ \t]*include[ \t]*[<\"](GL|GLFW|EGL|GLES[0-9]*|KHR)/")
foreach(source IN LISTS sources)
  file(STRINGS "${source}" lines REGEX "^[ \t]*#[ \t]*include")
  foreach(line IN LISTS lines)
    if(line MATCHES "${pattern}" OR line MATCHES "[<\"/]glew\\.h[>\"]" OR line MATCHES "[<\"/]glfw3")
      file(RELATIVE_PATH rel "${DIR}" "${source}")
      string(STRIP "${line}" line)
      list(APPEND offending "  ${rel}: ${line}")
    endif()
  endforeach()
endforeach()
list(LENGTH sources n)
if(offending)
  list(JOIN offending "\n" text)
  message(FATAL_ERROR "GL/GLEW/GLFW/EGL headers included under ${DIR} (use renderer's API: "
                      "renderer/surface.h, renderer/frame_drawer.h):\n${text}")
endif()
message(STATUS "check_no_gl_includes: ${n} files under ${DIR}, none includes a GL header")
