# The libFuzzer harness (clang only: configure with the fuzz preset).
add_executable(grasp_request_fuzzer request_fuzzer.cc)
target_link_libraries(grasp_request_fuzzer PRIVATE grasp::service grasp::compile_options)
target_compile_options(grasp_request_fuzzer PRIVATE -fsanitize=fuzzer)
target_link_options(grasp_request_fuzzer PRIVATE -fsanitize=fuzzer)
