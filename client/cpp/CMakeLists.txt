# grasp::client: the C++ client library; grasp-client: its command line.
add_library(grasp_client batch_chunks.cc command_line.cc enum_names.cc grasp_client.cc json_files.cc load_generator.cc
            model_names.cc output_formats.cc progress_bar.cc report.cc retry_hint.cc rotation_vector.cc status_names.cc)
add_library(grasp::client ALIAS grasp_client)
target_include_directories(grasp_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(grasp_client PUBLIC grasp::proto gRPC::grpc++ PRIVATE CLI11::CLI11 grasp::compile_options)

add_executable(grasp-client main.cc)
target_link_libraries(grasp-client PRIVATE grasp::client grasp::compile_options)
install(TARGETS grasp-client RUNTIME DESTINATION bin)
