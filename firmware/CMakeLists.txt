# The device daemon ftd-puppet and its library (config, pipeline, state machine, HTTP server,
# FAP outputs). firmware -> drivers -> core.
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(ftd_firmware STATIC
  config.cpp
  device_state.cpp
  metrics.cpp
  log.cpp
  http_request.cpp
  http_server.cpp
  listen_socket.cpp
  status_page.cpp
  fap_outputs.cpp
  daemon.cpp
  daemon_setup.cpp
  daemon_threads.cpp
  video_recorder.cpp
)
target_include_directories(ftd_firmware PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_firmware PUBLIC ftd_drivers ftd_display ftd_core ftd_version nlohmann_json::nlohmann_json
                      opencv_imgcodecs opencv_imgproc Threads::Threads PRIVATE ftd_warnings)

# The renderer (the FTD synthesis of core/synth) apart, so the pipeline's tests can use a test
# double and ftd_firmware stays free of the synthesis.
add_library(ftd_firmware_renderer STATIC renderer.cpp)
target_link_libraries(ftd_firmware_renderer PUBLIC ftd_firmware PRIVATE ftd_warnings)

add_executable(ftd-puppet main.cpp)
target_link_libraries(ftd-puppet PRIVATE ftd_firmware_renderer ftd_firmware ftd_cli
                      PkgConfig::SYSTEMD ftd_warnings)
install(TARGETS ftd-puppet RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT daemon)
