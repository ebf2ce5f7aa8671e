# cmake/packaging.cmake — `cpack -G DEB` in the build folder makes periscope_<version>_<arch>.deb.
#
# Depends comes from the shared libraries the binary and its media back end link (dpkg-shlibdeps
# reads both), plus what they load at run time without linking: Mesa's EGL vendor and drivers for
# the headless and window paths. Every part library is static, so the package holds the one
# binary, the media back end (lib/periscope/libperiscope_media.so, docs/backends.md), its shaders
# and the example config.
set(CPACK_PACKAGE_NAME periscope)
set(CPACK_PACKAGE_VENDOR "Periscope")
set(CPACK_PACKAGE_CONTACT "Periscope developers <periscope@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Telepresence passthrough for robot teleoperation (head pose to arm, stereo camera to headset)")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # periscope_0.1.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libegl-mesa0, libgl1-mesa-dri")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox, jackd2")
set(CPACK_STRIP_FILES ON)
include(CPack)
