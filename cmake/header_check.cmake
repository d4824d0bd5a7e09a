# grasp_add_header_check(NAME INCLUDE_ROOT TARGET...): a header includes what it uses. Compiles each
# header under the current source directory (recursively; folders named test/ aside) alone, as the
# only include of a translation unit of its own, written as the project's files write it (relative
# to INCLUDE_ROOT), with the include directories and compile options of the TARGETs. A header that
# leans on what its includers happened to include before it then fails the build. An object
# library, part of the default build where GRASP_HEADER_CHECK is on (the dev and core-only presets).
function(grasp_add_header_check name include_root)
  file(GLOB_RECURSE headers RELATIVE ${include_root} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  list(FILTER headers EXCLUDE REGEX "(^|/)test/")
  set(sources)
  foreach(header IN LISTS headers)
    string(MAKE_C_IDENTIFIER ${header} stem)
    set(source ${CMAKE_CURRENT_BINARY_DIR}/header_check/${stem}.cc)
    set(text "#include \"${header}\"  // alone: it must compile by itself\n")
    set(old "")
    if(EXISTS ${source})
      file(READ ${source} old)
    endif()
    if(NOT old STREQUAL text)  # rewritten only when it changes, so that nothing rebuilds needlessly
      file(WRITE ${source} ${text})
    endif()
    list(APPEND sources ${source})
  endforeach()
  add_library(${name} OBJECT ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} grasp::compile_options)
endfunction()
