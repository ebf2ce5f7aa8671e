# cmake/parts.cmake — how a part's headers are reached.
#
# A part's public headers are <part>/include/<part>/*.h, on its targets' PUBLIC include path.
# Its internal headers (<part>/src/, <part>/<backend>/) are included by their repository path,
# "robotlink/egm/udp_link.h", through a link to the part's folder alone, so a sibling part cannot
# reach them by accident: only the part's own targets and the white-box tests and benchmarks that
# link periscope::<part>_internals see them (docs/architecture.md).

# periscope_internal_headers(<part> <target>...): gives <target>s the part's internal headers.
function(periscope_internal_headers part)
  set(dir ${PROJECT_BINARY_DIR}/internal/${part})
  if(NOT EXISTS ${dir}/${part})
    file(MAKE_DIRECTORY ${dir})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${part} ${dir}/${part} SYMBOLIC)
  endif()
  foreach(target IN LISTS ARGN)
    target_include_directories(${target} PRIVATE ${dir})
  endforeach()
  if(NOT TARGET periscope_${part}_internals)
    add_library(periscope_${part}_internals INTERFACE)
    target_include_directories(periscope_${part}_internals INTERFACE ${dir})
    add_library(periscope::${part}_internals ALIAS periscope_${part}_internals)
  endif()
endfunction()
