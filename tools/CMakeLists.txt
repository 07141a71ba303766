# Offline command-line programs (their CLI parser and charts: common/).

add_executable(ftd-fap ftd_fap.cpp)
target_link_libraries(ftd-fap PRIVATE ftd_drivers ftd_cli ftd_warnings)

install(TARGETS ftd-fap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)

# What ftd-train and ftd-eval share: reading performer clips and the learning options.
add_library(ftd_learning_tools STATIC common/performer_clip.cpp common/train_options.cpp
            common/follow_report.cpp
            common/texture_report.cpp)
target_link_libraries(ftd_learning_tools PUBLIC ftd_core ftd_drivers ftd_cli ftd_plot opencv_videoio
                      opencv_imgcodecs nlohmann_json::nlohmann_json PRIVATE ftd_warnings)

add_executable(ftd-train ftd_train.cpp)
target_link_libraries(ftd-train PRIVATE ftd_learning_tools ftd_warnings)
install(TARGETS ftd-train RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)

add_executable(ftd-eval ftd_eval.cpp)
target_link_libraries(ftd-eval PRIVATE ftd_learning_tools ftd_warnings)
install(TARGETS ftd-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)

# Lists the cameras (V4L2 and libcamera) and test-captures from any source URI.
add_executable(ftd-probe ftd_probe.cpp)
target_link_libraries(ftd-probe PRIVATE ftd_drivers ftd_v4l2_sim ftd_cli ftd_warnings)
install(TARGETS ftd-probe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT daemon)

# Drawing the live tracker's state (overlay videos, contact sheets): ftd-track and the benchmarks.
find_package(nlohmann_json 3 REQUIRED)
add_library(ftd_track_draw STATIC common/track_draw.cpp)
target_include_directories(ftd_track_draw PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_track_draw PUBLIC ftd_core ftd_plot opencv_imgproc PRIVATE ftd_warnings)

add_executable(ftd-track ftd_track.cpp)
target_link_libraries(ftd-track PRIVATE ftd_core ftd_drivers ftd_cli ftd_track_draw
                      opencv_videoio opencv_imgcodecs nlohmann_json::nlohmann_json ftd_warnings)
target_compile_definitions(ftd-track PRIVATE FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")
install(TARGETS ftd-track RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)

add_executable(ftd-synth ftd_synth.cpp synth/command_line.cpp synth/driving_faps.cpp synth/frame_sink.cpp)
target_link_libraries(ftd-synth PRIVATE ftd_learning_tools ftd_warnings)
install(TARGETS ftd-synth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)

# The 3D mean face of the head-pose model, from clips (scripts/make-mean-face.sh).
add_executable(ftd-mean-face ftd_mean_face.cpp)
target_link_libraries(ftd-mean-face PRIVATE ftd_core ftd_drivers ftd_cli opencv_videoio ftd_warnings)
target_compile_definitions(ftd-mean-face PRIVATE FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")
