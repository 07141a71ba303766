find_package(benchmark REQUIRED)

add_executable(ftd_bench_mpeg4 bench_mpeg4.cpp)
target_link_libraries(ftd_bench_mpeg4 PRIVATE ftd_core benchmark::benchmark_main ftd_warnings)
target_include_directories(ftd_bench_mpeg4 PRIVATE ${PROJECT_SOURCE_DIR})

# Synthesis on real data: the model of the CTest fixture model.train_franck, the Mona Lisa and
# franck's first frames.
add_executable(ftd_bench_synth bench_synth.cpp)
target_link_libraries(ftd_bench_synth PRIVATE ftd_core ftd_learning_tools benchmark::benchmark ftd_warnings)
target_include_directories(ftd_bench_synth PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(ftd_bench_synth PRIVATE
  FTD_TEST_MODEL="${CMAKE_BINARY_DIR}/test-models/franck.ftd" FTD_DATA_DIR="${FTD_DATA_DIR}"
  FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")
