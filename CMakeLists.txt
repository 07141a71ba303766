cmake_minimum_required(VERSION 3.25)
project(ftd VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Facial texture driving: a capture-to-avatar device")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(FTD_WERROR "Treat warnings in the project's own code as errors" ON)
option(FTD_BUILD_TESTS "Build the unit and integration tests" ON)
option(FTD_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# FTD_SANITIZE: OFF, address (ASan+UBSan; ON is the same, kept for old build folders) or thread
# (TSan). ASan and TSan cannot be combined in one binary, hence one choice.
set(FTD_SANITIZE OFF CACHE STRING "Sanitizer build: OFF, address (ASan+UBSan, also ON) or thread")
set_property(CACHE FTD_SANITIZE PROPERTY STRINGS OFF address thread)
# libFuzzer (clang only, the `fuzz` preset): everything is instrumented for coverage and built
# with ASan+UBSan; the fuzz targets in tests/fuzz link libFuzzer's main. tests/fuzz/README.md.
option(FTD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)

# Warnings apply to the project's own targets only (third-party headers are SYSTEM).
add_library(ftd_warnings INTERFACE)
target_compile_options(ftd_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${FTD_WERROR}>:-Werror>)
string(TOLOWER "${FTD_SANITIZE}" _ftd_sanitize)
if(_ftd_sanitize STREQUAL "address" OR _ftd_sanitize STREQUAL "on")
  # -O1 (ASan's own advice): the programs' data tests (label programs) run dlib's detector and
  # shape fit, templates compiled into our own files, which at -O0 are several times slower
  # again; -O1 keeps the stacks exact enough and inlines little.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -O1)
  add_link_options(-fsanitize=address,undefined)
elseif(_ftd_sanitize STREQUAL "thread")
  # -O1: TSan slows code 5-15x, and -O0 on top of that makes the daemon tests miss their
  # deadlines; -O1 keeps line-exact stacks. The debug info comes from the build type (the tsan
  # preset is Debug: -g), so that CI can ask for less (.ci/run: -g1, line tables only).
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -O1)
  add_link_options(-fsanitize=thread)
elseif(NOT _ftd_sanitize STREQUAL "off" AND NOT _ftd_sanitize STREQUAL "")
  message(FATAL_ERROR "FTD_SANITIZE=${FTD_SANITIZE}: expected OFF, address or thread")
endif()
if(FTD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FTD_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  # fuzzer-no-link: coverage instrumentation without libFuzzer's main(); the fuzz targets alone
  # link -fsanitize=fuzzer. UBSan findings abort, so the fuzzer reports them as crashes.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc photo imgcodecs videoio)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(dlib 19 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# libsvm 3.24 from Debian: header in /usr/include/libsvm.
find_path(LIBSVM_INCLUDE_DIR svm.h PATH_SUFFIXES libsvm REQUIRED)
find_library(LIBSVM_LIBRARY svm REQUIRED)
find_package(PkgConfig REQUIRED)

# Where the data step (scripts/fetch-data.sh) unpacks the real clips; tests that need them are
# configured only when the files are there, and the README's commands always fetch them first.
set(FTD_DATA_DIR "${CMAKE_SOURCE_DIR}/.cache/data" CACHE PATH "Folder holding franck.mp4 etc.")
set(FTD_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Optional evaluation clips (d3, d18, ...)")
set(FTD_DLIB_LANDMARKS "/usr/share/dlib/shape_predictor_68_face_landmarks.dat" CACHE FILEPATH
    "dlib's 68-point shape predictor")

add_subdirectory(core)
add_subdirectory(common)
add_subdirectory(drivers)
add_subdirectory(firmware)
add_subdirectory(tools)

if(FTD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(FTD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(FTD_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# Installation (GNUInstallDirs; configure with -DCMAKE_INSTALL_PREFIX=/usr for the device, so the
# config goes to /etc) and the Debian packages: `scripts/package.sh` -> build/release/*.deb.
include(cmake/packaging.cmake)
