# Offline command-line programs.
add_library(ftd_cli STATIC common/cli.cpp)
target_include_directories(ftd_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_cli PRIVATE ftd_warnings)

add_executable(ftd-fap ftd_fap.cpp)
target_link_libraries(ftd-fap PRIVATE ftd_drivers ftd_cli ftd_warnings)

install(TARGETS ftd-fap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# What ftd-train and ftd-eval share: reading performer clips and the learning options.
add_library(ftd_learning_tools STATIC common/performer_clip.cpp common/train_options.cpp common/plot.cpp)
target_link_libraries(ftd_learning_tools PUBLIC ftd_core ftd_drivers ftd_cli opencv_videoio
                      opencv_imgcodecs nlohmann_json::nlohmann_json PRIVATE ftd_warnings)

add_executable(ftd-train ftd_train.cpp)
target_link_libraries(ftd-train PRIVATE ftd_learning_tools ftd_warnings)
install(TARGETS ftd-train RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(ftd-eval ftd_eval.cpp)
target_link_libraries(ftd-eval PRIVATE ftd_learning_tools ftd_warnings)
install(TARGETS ftd-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(ftd-synth ftd_synth.cpp)
target_link_libraries(ftd-synth PRIVATE ftd_learning_tools ftd_warnings)
install(TARGETS ftd-synth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
