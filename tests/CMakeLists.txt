find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: fast, no real data; these also run under the ASan+UBSan preset in CI.
add_executable(ftd_unit_tests
  mpeg4/test_fapu_faps.cpp
  mpeg4/test_tables.cpp
  mpeg4/test_fap_file.cpp
  track/test_one_euro.cpp
  track/test_face_shape.cpp
  track/test_neutral_calibrator.cpp
)
target_link_libraries(ftd_unit_tests PRIVATE ftd_core ftd_drivers GTest::gtest_main ftd_warnings)
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/mpeg4/faps.tsv")
  target_compile_definitions(ftd_unit_tests PRIVATE
    FTD_FAPS_TSV="${PROJECT_SOURCE_DIR}/../shared/mpeg4/faps.tsv")
endif()
gtest_discover_tests(ftd_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The command-line tools on small files of our own.
add_test(NAME ftd_fap.check_valid COMMAND ftd-fap --check ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap)
add_test(NAME ftd_fap.summary COMMAND ftd-fap ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap)
set_tests_properties(ftd_fap.summary PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "53 +stretch_l_cornerlip_o +MW +3 +0 +160")
add_test(NAME ftd_fap.check_invalid COMMAND ftd-fap --check ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_count.fap)
set_tests_properties(ftd_fap.check_invalid PROPERTIES LABELS unit WILL_FAIL TRUE)
add_test(NAME ftd_fap.invalid_message COMMAND ftd-fap --check ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_count.fap)
set_tests_properties(ftd_fap.invalid_message PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "bad_count.fap:6: data line has 2 values")
add_test(NAME ftd_fap.missing_file COMMAND ftd-fap /nonexistent.fap)
set_tests_properties(ftd_fap.missing_file PROPERTIES LABELS unit WILL_FAIL TRUE)
set_tests_properties(ftd_fap.check_valid PROPERTIES LABELS unit)

# Tests on the real clips and the real dlib model: they need the data step (scripts/fetch-data.sh),
# which both README commands run first.
add_executable(ftd_data_tests
  face/test_face_landmarker.cpp
  track/test_face_tracker.cpp
)
target_link_libraries(ftd_data_tests PRIVATE ftd_core ftd_drivers opencv_videoio opencv_imgcodecs
                      GTest::gtest_main ftd_warnings)
target_compile_definitions(ftd_data_tests PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}"
  FTD_SHARED_DATA_DIR="${FTD_SHARED_DATA_DIR}")
gtest_discover_tests(ftd_data_tests PROPERTIES LABELS data DISCOVERY_TIMEOUT 60)

# ftd-track: its errors (no model or clip needed: the source is checked first) ...
add_test(NAME ftd_track.missing_source
         COMMAND ftd-track --source /nonexistent/clip.mp4 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/x.fap)
set_tests_properties(ftd_track.missing_source PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "ftd-track: --source: cannot read '/nonexistent/clip.mp4'")
add_test(NAME ftd_track.unsupported_uri
         COMMAND ftd-track --source v4l2:/dev/video0 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/x.fap)
set_tests_properties(ftd_track.unsupported_uri PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "only clip paths and replay:PATH are supported")
add_test(NAME ftd_track.not_a_video
         COMMAND ftd-track --source ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap
                 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/x.fap)
set_tests_properties(ftd_track.not_a_video PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "smile.fap' is not a video OpenCV can read")
add_test(NAME ftd_track.bad_pick
         COMMAND ftd-track --source x.mp4 --out-fap x.fap --pick sideways)
set_tests_properties(ftd_track.bad_pick PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--pick: expected largest or central, got 'sideways'")
# ... and a real clip through a replay URI: a .fap that ftd-fap accepts, with FAPs in it.
add_test(NAME ftd_track.franck_fap
         COMMAND ftd-track --source "replay:${FTD_DATA_DIR}/franck.mp4?realtime=0" --max-frames 72
                 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/franck72.fap
                 --out-json ${CMAKE_CURRENT_BINARY_DIR}/franck72.json)
set_tests_properties(ftd_track.franck_fap PROPERTIES LABELS data FIXTURES_SETUP franck_fap
  PASS_REGULAR_EXPRESSION "72 frames, face in 72 \\(100.0%\\), FAPs in [1-9][0-9]")
add_test(NAME ftd_track.franck_fap_valid
         COMMAND ftd-fap --check ${CMAKE_CURRENT_BINARY_DIR}/franck72.fap)
set_tests_properties(ftd_track.franck_fap_valid PROPERTIES LABELS data FIXTURES_REQUIRED franck_fap
  PASS_REGULAR_EXPRESSION "valid .fap 2.1, 72 frames")
add_test(NAME ftd_track.franck_fap_summary
         COMMAND ftd-fap ${CMAKE_CURRENT_BINARY_DIR}/franck72.fap)
set_tests_properties(ftd_track.franck_fap_summary PROPERTIES LABELS data FIXTURES_REQUIRED franck_fap
  PASS_REGULAR_EXPRESSION "50 +head_roll")
