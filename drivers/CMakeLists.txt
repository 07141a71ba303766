# ftd_drivers: everything that touches the outside world (files, cameras, sinks).
add_library(ftd_drivers
  files/file_io.cpp
)
target_include_directories(ftd_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_drivers PUBLIC ftd_core PRIVATE ftd_warnings)
