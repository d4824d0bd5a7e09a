add_subdirectory(cpp)

# The Python client's stubs, generated from proto/ at build time into
# client/python/grasp_client/_generated (ignored by git).
file(GLOB GRASP_PROTO_FILES ${PROJECT_SOURCE_DIR}/proto/grasp/v1/*.proto)
set(python_stamp ${CMAKE_CURRENT_BINARY_DIR}/python_stubs.stamp)
add_custom_command(
  OUTPUT ${python_stamp}
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/gen-python-stubs
  COMMAND ${CMAKE_COMMAND} -E touch ${python_stamp}
  DEPENDS ${GRASP_PROTO_FILES} ${PROJECT_SOURCE_DIR}/scripts/gen-python-stubs
  COMMENT "Python stubs of grasp.v1")
add_custom_target(python_stubs ALL DEPENDS ${python_stamp})

# grasp_client._engine, behind grasp_client.LocalEngine: the service's own methods in the Python
# process (server/local_engine.h), a pybind11 module (Debian pybind11-dev) for /usr/bin/python3,
# built into client/python/grasp_client (ignored by git) beside the stubs, where the clone's
# package finds it (the last build of any preset wins). Without pybind11 it is not built, and
# LocalEngine() says it is unavailable. Nor under the sanitizers: an instrumented module cannot load
# into an uninstrumented Python (their python_client run skips the LocalEngine tests).
set(PYTHON_EXECUTABLE /usr/bin/python3)
if(NOT GRASP_SANITIZE AND NOT GRASP_FUZZ)
  find_package(pybind11 CONFIG QUIET)
endif()
if(pybind11_FOUND)
  pybind11_add_module(grasp_python_engine MODULE python/engine_module.cc)
  set_target_properties(grasp_python_engine PROPERTIES OUTPUT_NAME _engine
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python/grasp_client)
  target_link_libraries(grasp_python_engine PRIVATE grasp::service grasp::compile_options)
elseif(NOT GRASP_SANITIZE AND NOT GRASP_FUZZ)
  message(STATUS "pybind11 not found: grasp_client.LocalEngine is not built (scripts/install-deps installs it)")
endif()

if(GRASP_BUILD_TESTS)
  # Debian's python3-grpcio and friends live under /usr/bin/python3, not the first python3 on PATH.
  add_test(NAME python_client
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/tests)
  # (the sanitized server is several times slower, and the suite runs beside other tests under
  # ctest -j: the last sanitized run was half done at 600 s)
  if(GRASP_SANITIZE)
    set(python_client_timeout 2400)
  else()
    set(python_client_timeout 600)
  endif()
  set_tests_properties(python_client PROPERTIES
    ENVIRONMENT "GRASP_SERVER_BIN=$<TARGET_FILE:grasp-server>;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT ${python_client_timeout}
    COST 1000)  # the longest test: started first, so that the short ones run beside it
endif()
