find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: fast, no real data; these also run under the ASan+UBSan preset in CI.
add_executable(ftd_unit_tests
  mpeg4/test_fapu_faps.cpp
  mpeg4/test_tables.cpp
  mpeg4/test_fap_file.cpp
  geometry/test_piecewise_affine.cpp
  synth/test_synth.cpp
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
)
target_link_libraries(ftd_data_tests PRIVATE ftd_core ftd_drivers opencv_videoio opencv_imgcodecs
                      GTest::gtest_main ftd_warnings)
target_compile_definitions(ftd_data_tests PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}"
  FTD_SHARED_DATA_DIR="${FTD_SHARED_DATA_DIR}")
gtest_discover_tests(ftd_data_tests PROPERTIES LABELS data DISCOVERY_TIMEOUT 60)

# A real model trained from franck.mp4 by the real ftd-train, shared by the tests that need one
# (CTest fixture: runs first, once).
set(FTD_TEST_MODEL "${CMAKE_BINARY_DIR}/test-models/franck.ftd")
add_test(NAME model.train_franck
         COMMAND ftd-train --clip ${FTD_DATA_DIR}/franck.mp4 --out ${FTD_TEST_MODEL}
                 --max-frames 300 --search-seconds 5)
set_tests_properties(model.train_franck PROPERTIES FIXTURES_SETUP franck_model LABELS data)
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/test-models")

# Synthesis on real data: the Mona Lisa driven by franck through the fixture's model.
add_executable(ftd_synth_data_tests synth/test_synth_data.cpp)
target_link_libraries(ftd_synth_data_tests PRIVATE ftd_core ftd_learning_tools opencv_imgcodecs
                      GTest::gtest_main ftd_warnings)
target_compile_definitions(ftd_synth_data_tests PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}"
  FTD_TEST_MODEL="${FTD_TEST_MODEL}")
gtest_discover_tests(ftd_synth_data_tests PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                     DISCOVERY_TIMEOUT 60)

# ftd-synth on the command line. Exit status 2 for a bad command line, 1 for data that fails.
add_test(NAME ftd_synth.help COMMAND ftd-synth --help)
set_tests_properties(ftd_synth.help PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "--drive VIDEO")
add_test(NAME ftd_synth.usage_exit_2 COMMAND sh -c "$<TARGET_FILE:ftd-synth> --model m --target t; test $? -eq 2")
set_tests_properties(ftd_synth.usage_exit_2 PROPERTIES LABELS unit)
add_test(NAME ftd_synth.liu_needs_drive COMMAND sh -c
         "$<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --method liu 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.liu_needs_drive PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "needs the performer")
add_test(NAME ftd_synth.bad_ratio_limits COMMAND sh -c
         "$<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --ratio-limits 2,3 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.bad_ratio_limits PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "--ratio-limits")
set(SYNTH_OUT "${CMAKE_CURRENT_BINARY_DIR}/synth-out")
add_test(NAME ftd_synth.missing_target_exit_1 COMMAND sh -c
         "$<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target /nonexistent.png --faps ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap --out ${SYNTH_OUT}/none 2>&1; test $? -eq 1")
set_tests_properties(ftd_synth.missing_target_exit_1 PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "cannot read as an image")
add_test(NAME ftd_synth.fap_file_to_pngs COMMAND sh -c
         "rm -rf ${SYNTH_OUT}/smile && $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --faps ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap --out ${SYNTH_OUT}/smile --sheet ${SYNTH_OUT}/smile.png && test -s ${SYNTH_OUT}/smile/frame_000002.png && test ! -e ${SYNTH_OUT}/smile/frame_000003.png && test -s ${SYNTH_OUT}/smile.png")
set_tests_properties(ftd_synth.fap_file_to_pngs PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "3 frames at 25.00 fps")
add_test(NAME ftd_synth.drive_video_to_avi COMMAND sh -c
         "rm -f ${SYNTH_OUT}/drive.avi && $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --drive ${FTD_DATA_DIR}/franck.mp4 --first-frames 48 --out ${SYNTH_OUT}/drive.avi --sheet ${SYNTH_OUT}/drive.png --compare --sheet-rows 4 && test -s ${SYNTH_OUT}/drive.avi && test -s ${SYNTH_OUT}/drive.png")
set_tests_properties(ftd_synth.drive_video_to_avi PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "48 frames at 24.00 fps")
file(MAKE_DIRECTORY "${SYNTH_OUT}")
