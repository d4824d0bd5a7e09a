# What `cmake --install` and `cpack` make of the service build (docs/cpp.md):
#   runtime      bin/grasp-server and bin/grasp-client (their install() rules are beside them)
#   development  grasp::client and grasp::proto (static), their headers under include/grasp, and the
#                CMake package, lib/cmake/grasp, that find_package(grasp CONFIG) reads
# `cpack -G DEB` makes grasp_<version>_<arch>.deb of the runtime component, for lab machines
# without containers: `sudo apt install ./grasp_*.deb` installs what the binaries link.
include(CMakePackageConfigHelpers)

set(GRASP_CMAKE_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/grasp)
install(EXPORT grasp-targets NAMESPACE grasp:: DESTINATION ${GRASP_CMAKE_PACKAGE_DIR} COMPONENT development)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/grasp-config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/grasp-config.cmake INSTALL_DESTINATION ${GRASP_CMAKE_PACKAGE_DIR})
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/grasp-config-version.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/grasp-config.cmake ${CMAKE_CURRENT_BINARY_DIR}/grasp-config-version.cmake
        DESTINATION ${GRASP_CMAKE_PACKAGE_DIR} COMPONENT development)

set(CPACK_PACKAGE_NAME grasp)
set(CPACK_PACKAGE_VENDOR grasp)
# A lab building its own package puts its own contact here (-DGRASP_PACKAGE_MAINTAINER=...).
set(GRASP_PACKAGE_MAINTAINER "grasp maintainers <grasp@localhost>" CACHE STRING "The .deb's Maintainer field")
set(CPACK_PACKAGE_CONTACT "${GRASP_PACKAGE_MAINTAINER}")
# The .deb's Description: the summary line, then the rest (CPack indents it as Debian wants).
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}: grasp-server and grasp-client")
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION "grasp-server serves the minimum-torque model of the human tripod grasp over gRPC
(grasp.v1.GraspService: predictions, grip-force sweeps, batches scored against observed forces,
fits of the torque weights, focus maps); grasp-client calls it from the command line.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME grasp)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Depends from what the binaries link (dpkg-shlibdeps, from Debian's dpkg-dev, which CPack runs on
# the files `file` finds to be ELF), else Debian 12's names of the libraries they link.
find_program(GRASP_DPKG_SHLIBDEPS dpkg-shlibdeps)
find_program(GRASP_FILE_COMMAND file)
if(GRASP_DPKG_SHLIBDEPS AND GRASP_FILE_COMMAND)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "libgrpc++1.51, libgrpc29, libprotobuf32, libabsl20220623, libre2-9, libc-ares2, libspdlog1.10, libfmt9,\
 libprometheus-cpp-core1.0, libprometheus-cpp-pull1.0, libcivetweb1, libcpp-httplib0.11, libnlopt0, libssl3, libstdc++6, libgcc-s1, libc6")
endif()
# The browser viewer's three.js is Debian's, read at start from /usr/share/javascript/three: not a
# library the binaries link, so named here (without it the viewer's page says three.js is missing).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "libjs-three")
include(CPack)
