find_package(benchmark REQUIRED)

add_executable(ftd_bench_mpeg4 bench_mpeg4.cpp)
target_link_libraries(ftd_bench_mpeg4 PRIVATE ftd_core benchmark::benchmark_main ftd_warnings)
target_include_directories(ftd_bench_mpeg4 PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(ftd_bench_learning bench_learning.cpp)
target_link_libraries(ftd_bench_learning PRIVATE ftd_learning_tools benchmark::benchmark_main ftd_warnings)
target_compile_definitions(ftd_bench_learning PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")

add_executable(ftd_bench_drivers bench_drivers.cpp)
target_link_libraries(ftd_bench_drivers PRIVATE ftd_drivers ftd_v4l2_sim benchmark::benchmark_main
                      ftd_warnings)
if(EXISTS "${FTD_DATA_DIR}/franck.mp4")
  target_compile_definitions(ftd_bench_drivers PRIVATE FTD_DATA_DIR="${FTD_DATA_DIR}")
endif()

# The live tracker against dlib detect-on-every-frame on the real clips (a program printing
# figures, not a Google Benchmark: each figure is a whole-clip measurement).
add_executable(ftd_bench_track bench_track.cpp)
target_link_libraries(ftd_bench_track PRIVATE ftd_core ftd_cli ftd_track_draw opencv_videoio
                      opencv_imgcodecs ftd_warnings)
target_include_directories(ftd_bench_track PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(ftd_bench_track PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_SHARED_DATA_DIR="${FTD_SHARED_DATA_DIR}"
  FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")

# The whole ftd-puppet pipeline on a 640x480 replay: per-frame cost, latency, CPU share, peak RSS
# (a program printing figures).
add_executable(ftd_bench_firmware bench_firmware.cpp)
target_link_libraries(ftd_bench_firmware PRIVATE ftd_firmware_renderer ftd_firmware ftd_cli
                      opencv_videoio ftd_warnings)
target_compile_definitions(ftd_bench_firmware PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")

# Synthesis on real data: the model of the CTest fixture model.train_franck, the Mona Lisa and
# franck's first frames.
add_executable(ftd_bench_synth bench_synth.cpp)
target_link_libraries(ftd_bench_synth PRIVATE ftd_core ftd_learning_tools benchmark::benchmark ftd_warnings)
target_include_directories(ftd_bench_synth PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(ftd_bench_synth PRIVATE
  FTD_TEST_MODEL="${CMAKE_BINARY_DIR}/test-models/franck.ftd" FTD_DATA_DIR="${FTD_DATA_DIR}"
  FTD_TEST_LOCAL_MODEL="${CMAKE_BINARY_DIR}/test-models/franck-local.ftd"
  FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")

# The shape predictor's fit alone, with warm and with evicted caches.
add_executable(ftd_bench_face bench_face.cpp)
target_link_libraries(ftd_bench_face PRIVATE ftd_core opencv_videoio benchmark::benchmark_main ftd_warnings)
target_include_directories(ftd_bench_face PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(ftd_bench_face PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")
