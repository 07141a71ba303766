# Offline command-line programs.
add_library(ftd_cli STATIC common/cli.cpp)
target_include_directories(ftd_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_cli PRIVATE ftd_warnings)

add_executable(ftd-fap ftd_fap.cpp)
target_link_libraries(ftd-fap PRIVATE ftd_drivers ftd_cli ftd_warnings)

install(TARGETS ftd-fap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Lists the cameras (V4L2 and libcamera) and test-captures from any source URI.
add_executable(ftd-probe ftd_probe.cpp)
target_link_libraries(ftd-probe PRIVATE ftd_drivers ftd_v4l2_sim ftd_cli ftd_warnings)
install(TARGETS ftd-probe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
