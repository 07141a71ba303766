# ftd_drivers: everything that touches the outside world (files, cameras, sinks).
# libcamera's headers are used by drivers/libcamera/*.cpp only; nothing public includes them.
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
# The MJPEG video sink: libjpeg-turbo's encoder (sinks/jpeg_encoder.cpp) and FFmpeg's muxers
# (sinks/frame_sink.cpp); private, no public header includes them.
pkg_check_modules(LIBJPEG REQUIRED IMPORTED_TARGET libjpeg)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)

add_library(ftd_drivers
  files/file_io.cpp
  files/image_file.cpp
  camera/pixel_format.cpp
  camera/convert.cpp
  camera/frame.cpp
  camera/clock.cpp
  camera/source_uri.cpp
  camera/open_source.cpp
  v4l2/linux_v4l2.cpp
  v4l2/v4l2_query.cpp
  v4l2/v4l2_source.cpp
  replay/replay_source.cpp
  faults/fault_spec.cpp
  faults/faulty_source.cpp
  libcamera/libcamera_config.cpp
  libcamera/libcamera_source.cpp
  libcamera/libcamera_log.cpp
  sinks/frame_sink.cpp
  sinks/jpeg_encoder.cpp
)
target_include_directories(ftd_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_drivers PUBLIC ftd_core ${OpenCV_LIBS} Threads::Threads
                      PRIVATE PkgConfig::LIBCAMERA PkgConfig::LIBJPEG PkgConfig::LIBAV ftd_warnings)
target_include_directories(ftd_drivers SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# The simulated V4L2 camera: a test double that follows the kernel's streaming semantics, for the
# tests, the benchmarks and demos on machines without a camera. Not part of the device build.
add_library(ftd_v4l2_sim STATIC v4l2/simulated_v4l2.cpp)
target_link_libraries(ftd_v4l2_sim PUBLIC ftd_drivers PRIVATE ftd_warnings)

# The kiosk's own screen (output.display) through SDL2; SDL's headers stay inside
# display/sdl_display.cpp. screen_layout.cpp is the pure picture arithmetic it shows.
pkg_check_modules(SDL2 REQUIRED IMPORTED_TARGET sdl2)
add_library(ftd_display STATIC
  display/screen_layout.cpp
  display/sdl_display.cpp
)
target_link_libraries(ftd_display PUBLIC ftd_core opencv_core opencv_imgproc Threads::Threads
                      PRIVATE PkgConfig::SDL2 ftd_warnings)
target_include_directories(ftd_display PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(ftd_display SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
