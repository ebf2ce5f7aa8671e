# cmake/optional_parts.cmake — the parts a build may leave out; each defaults ON when found.
#
# PERISCOPE_WITH_JACK     libjack: the port patchbay (audio --measure-latency loopbacks, tests)
# PERISCOPE_WITH_OPENHMD  OpenHMD: headset pose source and live HMD lens profiles
# PERISCOPE_WITH_X11      Xlib: screenshots of the window as the X server shows it
# A feature left out still builds: asking for it gives an error saying this build lacks it.

pkg_check_modules(JACK QUIET IMPORTED_TARGET jack)
pkg_check_modules(OPENHMD QUIET IMPORTED_TARGET openhmd)
pkg_check_modules(X11 QUIET IMPORTED_TARGET x11)

# periscope_optional(<option> <found> <what> <debian package>)
function(periscope_optional option found what package)
  if(found)
    set(default ON)
  else()
    set(default OFF)
  endif()
  option(${option} "Build with ${what}" ${default})
  if(${option} AND NOT found)
    message(FATAL_ERROR "${option}=ON but ${what} was not found: install ${package}, or "
                        "configure with -D${option}=OFF to build without it")
  endif()
  if(${option})
    message(STATUS "Periscope: with ${what}")
  else()
    message(STATUS "Periscope: WITHOUT ${what} (${option}=OFF)")
  endif()
endfunction()

periscope_optional(PERISCOPE_WITH_JACK "${JACK_FOUND}" "JACK (libjack)" libjack-jackd2-dev)
periscope_optional(PERISCOPE_WITH_OPENHMD "${OPENHMD_FOUND}" "OpenHMD" libopenhmd-dev)
periscope_optional(PERISCOPE_WITH_X11 "${X11_FOUND}" "X11 (Xlib)" libx11-dev)

# PERISCOPE_WITH_JACK=1 or 0 (and the others) for code that must know, e.g. tests that skip.
function(periscope_feature_definitions target)
  foreach(f JACK OPENHMD X11)
    if(PERISCOPE_WITH_${f})
      target_compile_definitions(${target} PRIVATE PERISCOPE_WITH_${f}=1)
    else()
      target_compile_definitions(${target} PRIVATE PERISCOPE_WITH_${f}=0)
    endif()
  endforeach()
endfunction()
