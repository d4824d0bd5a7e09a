# grasp::core: the numerics of the minimum-torque model, on Eigen and NLopt only.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)

# Every .cc under grasp/core (its folders hand/, statics/, solvers/, models/, analysis/,
# experiment/ and the shared vocabulary at the top) is part of the library, the tests aside: a new
# model or rule is its own file, with no list to edit here.
file(GLOB_RECURSE GRASP_CORE_SOURCES CONFIGURE_DEPENDS grasp/core/*.cc)
list(FILTER GRASP_CORE_SOURCES EXCLUDE REGEX "/grasp/core/test/")

add_library(grasp_core ${GRASP_CORE_SOURCES})
add_library(grasp::core ALIAS grasp_core)
target_include_directories(grasp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_core PUBLIC Eigen3::Eigen PRIVATE NLopt::nlopt grasp::compile_options)
target_compile_features(grasp_core PUBLIC cxx_std_20)
set_target_properties(grasp_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(GRASP_HEADER_CHECK)
  grasp_add_header_check(grasp_core_header_check ${CMAKE_CURRENT_SOURCE_DIR} grasp::core)
endif()

add_executable(grasp-solve-example examples/solve_example.cc)
target_link_libraries(grasp-solve-example PRIVATE grasp::core grasp::compile_options)

if(GRASP_BUILD_TESTS)
  file(GLOB GRASP_CORE_TESTS CONFIGURE_DEPENDS grasp/core/test/*_test.cc)
  add_executable(grasp_core_tests ${GRASP_CORE_TESTS})
  target_link_libraries(grasp_core_tests PRIVATE grasp::core grasp::compile_options GTest::gtest_main)
  gtest_discover_tests(grasp_core_tests DISCOVERY_TIMEOUT 60)

  # The full check of the grip-force search (100,000 hard and 1,000 soft conditions, issue 14 item 3
  # and issue 22 item 1), optimised whatever the build type: its own -O2 copy of the core, so that
  # the Debug tree runs it in about a minute on 2 cores. Part of the test command in the dev tree;
  # left out of the core-only and sanitize trees (GRASP_FULL_SEARCH_CHECK), where it would only
  # repeat the same numerics more slowly.
  if(GRASP_FULL_SEARCH_CHECK)
    add_library(grasp_core_optimised STATIC ${GRASP_CORE_SOURCES})
    target_include_directories(grasp_core_optimised PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(grasp_core_optimised PUBLIC Eigen3::Eigen PRIVATE NLopt::nlopt grasp::compile_options)
    target_compile_options(grasp_core_optimised PRIVATE -O2)
    find_package(Threads REQUIRED)
    add_executable(grasp_grip_force_search_check grasp/core/test/grip_force_search_check.cc)
    target_link_libraries(grasp_grip_force_search_check PRIVATE grasp_core_optimised grasp::compile_options Threads::Threads)
    target_compile_options(grasp_grip_force_search_check PRIVATE -O2)
    add_test(NAME grip_force_search_full_check COMMAND grasp_grip_force_search_check)
    set_tests_properties(grip_force_search_full_check PROPERTIES LABELS full-check TIMEOUT 600)
  endif()
endif()
