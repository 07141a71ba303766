# What the offline tools and the daemon both stand on, apart from either (layers: neither
# firmware/ nor tools/ reaches into the other).

# The version of project(VERSION) in the top-level CMakeLists.txt, compiled into this one file
# only, so every program, /status.json and /metrics say the same (and a version bump rebuilds
# one file).
add_library(ftd_version STATIC version/version.cpp)
target_include_directories(ftd_version PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(ftd_version PRIVATE FTD_VERSION="${PROJECT_VERSION}")
target_link_libraries(ftd_version PRIVATE ftd_warnings)

# Command-line parsing: declared options, generated --help, --version, -h and --.
add_library(ftd_cli STATIC cli/cli.cpp)
target_include_directories(ftd_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_cli PUBLIC ftd_version PRIVATE ftd_warnings)

# Charts and contact sheets, for every program that writes pictures.
add_library(ftd_plot STATIC plot/plot.cpp)
target_include_directories(ftd_plot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_plot PUBLIC opencv_core opencv_imgproc PRIVATE ftd_warnings)
