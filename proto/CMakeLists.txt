# grasp::proto: the generated protobuf and gRPC code of grasp.v1, in one library target.
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(GRASP_PROTOS grasp/v1/types.proto grasp/v1/errors.proto grasp/v1/grasp_service.proto)
set(generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${generated_dir})

set(generated_sources)
foreach(proto ${GRASP_PROTOS})
  get_filename_component(dir ${proto} DIRECTORY)
  get_filename_component(name ${proto} NAME_WE)
  set(stem ${generated_dir}/${dir}/${name})
  set(outputs ${stem}.pb.cc ${stem}.pb.h)
  set(grpc_flags)
  if(name STREQUAL "grasp_service")
    list(APPEND outputs ${stem}.grpc.pb.cc ${stem}.grpc.pb.h)
    set(grpc_flags --grpc_out=${generated_dir} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN})
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${generated_dir}
            ${grpc_flags} ${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    COMMENT "protoc ${proto}")
  list(APPEND generated_sources ${outputs})
endforeach()

# The standard health-checking protocol, from Debian's grpc-proto package, for the clients.
set(GRPC_PROTO_DIR /usr/share/grpc-proto CACHE PATH "Where grpc-proto's .proto files are")
set(health_stem ${generated_dir}/grpc/health/v1/health)
add_custom_command(
  OUTPUT ${health_stem}.pb.cc ${health_stem}.pb.h ${health_stem}.grpc.pb.cc ${health_stem}.grpc.pb.h
  COMMAND protobuf::protoc --proto_path=${GRPC_PROTO_DIR} --cpp_out=${generated_dir}
          --grpc_out=${generated_dir} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
          grpc/health/v1/health.proto
  DEPENDS ${GRPC_PROTO_DIR}/grpc/health/v1/health.proto
  COMMENT "protoc grpc/health/v1/health.proto")
list(APPEND generated_sources ${health_stem}.pb.cc ${health_stem}.pb.h ${health_stem}.grpc.pb.cc
     ${health_stem}.grpc.pb.h)

# Server reflection v1alpha (what gRPC 1.51 serves), for the tests that check it answers.
set(reflection_stem ${generated_dir}/grpc/reflection/v1alpha/reflection)
add_custom_command(
  OUTPUT ${reflection_stem}.pb.cc ${reflection_stem}.pb.h ${reflection_stem}.grpc.pb.cc
         ${reflection_stem}.grpc.pb.h
  COMMAND protobuf::protoc --proto_path=${GRPC_PROTO_DIR} --cpp_out=${generated_dir}
          --grpc_out=${generated_dir} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
          grpc/reflection/v1alpha/reflection.proto
  DEPENDS ${GRPC_PROTO_DIR}/grpc/reflection/v1alpha/reflection.proto
  COMMENT "protoc grpc/reflection/v1alpha/reflection.proto")
add_library(grasp_reflection_proto ${reflection_stem}.pb.cc ${reflection_stem}.grpc.pb.cc)
add_library(grasp::reflection_proto ALIAS grasp_reflection_proto)
target_include_directories(grasp_reflection_proto PUBLIC ${generated_dir})
target_link_libraries(grasp_reflection_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

add_library(grasp_proto ${generated_sources})
add_library(grasp::proto ALIAS grasp_proto)
target_include_directories(grasp_proto PUBLIC $<BUILD_INTERFACE:${generated_dir}>)
target_link_libraries(grasp_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(grasp_proto PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME proto)
# Installed with grasp::client, whose headers include grasp/v1's (grpc/health/v1's code is inside
# the library, and no public header includes it).
install(TARGETS grasp_proto EXPORT grasp-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${generated_dir}/grasp/v1 DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/grasp
        COMPONENT development FILES_MATCHING PATTERN "*.h")
