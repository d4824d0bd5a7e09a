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

if(GRASP_BUILD_TESTS)
  # Debian's python3-grpcio and friends live under /usr/bin/python3, not the first python3 on PATH.
  add_test(NAME python_client
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_client PROPERTIES
    ENVIRONMENT "GRASP_SERVER_BIN=$<TARGET_FILE:grasp-server>;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 600)
endif()
