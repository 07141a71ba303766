find_package(GTest REQUIRED)
include(GoogleTest)

# Under ASan the tests' own sources compile at -O0, the code they test (core, drivers, firmware,
# tools) at the asan build's -O1: the test sources were half of that build's compile CPU (565 of
# 1102 s), and -O0 takes about a quarter less (tests/synth/test_mouth.cpp 25.2 -> 19.0 s), while
# what a test spends its time in is the code it tests.
if(_ftd_sanitize STREQUAL "address" OR _ftd_sanitize STREQUAL "on")
  add_compile_options(-O0)
endif()

# How a unit-test executable's tests become CTest tests. The dev and release builds register each
# test on its own (gtest_discover_tests): a fresh process per test, and CTest names the test that
# failed. Under a sanitizer a fresh process costs 0.5-1 s before the test starts (the sanitizer's
# runtime, ~270 shared libraries mapped, LeakSanitizer's scan at exit): 357 of the ASan stage's
# 776 s of test time went to its 395 tests of under 3 s. There the executable runs in SHARDS
# processes instead (gtest's own sharding: GTEST_TOTAL_SHARDS, GTEST_SHARD_INDEX; every test
# still passes or fails by name in the shard's output), named TARGET.shardI. A test that needs a
# process of its own (OWN_PROCESS: it sets what a library reads once per process) gets one, named
# as the test; SKIP_UNDER_TSAN names the tests left out under ThreadSanitizer (why: at the call).
function(ftd_add_gtests target)
  cmake_parse_arguments(A "" "SHARDS" "LABELS;ENVIRONMENT;OWN_PROCESS;SKIP_UNDER_TSAN" ${ARGN})
  if(_ftd_sanitize STREQUAL "" OR _ftd_sanitize STREQUAL "off")
    # gtest_discover_tests flattens a list given in PROPERTIES: the first label there, all of
    # them from a CTest include run after the discovered tests' own.
    list(GET A_LABELS 0 first)
    set(props LABELS ${first})
    if(A_ENVIRONMENT)
      list(APPEND props ENVIRONMENT "${A_ENVIRONMENT}")
    endif()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
    list(LENGTH A_LABELS count)
    if(count GREATER 1)
      set(include "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
      file(WRITE "${include}" "foreach(t IN LISTS ${target}_TESTS)\n"
                              "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${A_LABELS}\")\n"
                              "endforeach()\n")
      set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${include}")
    endif()
    return()
  endif()
  set(skip ${A_OWN_PROCESS})
  if(_ftd_sanitize STREQUAL "thread")
    list(APPEND skip ${A_SKIP_UNDER_TSAN})
  endif()
  set(env ${A_ENVIRONMENT} "GTEST_TOTAL_SHARDS=${A_SHARDS}")
  if(skip)
    list(JOIN skip ":" negative)
    list(APPEND env "GTEST_FILTER=-${negative}")
  endif()
  math(EXPR last "${A_SHARDS} - 1")
  foreach(i RANGE ${last})
    add_test(NAME ${target}.shard${i} COMMAND ${target})
    set_tests_properties(${target}.shard${i} PROPERTIES LABELS "${A_LABELS}"
                         ENVIRONMENT "${env};GTEST_SHARD_INDEX=${i}")
  endforeach()
  foreach(t IN LISTS A_OWN_PROCESS)
    add_test(NAME ${t} COMMAND ${target} --gtest_filter=${t})
    set_tests_properties(${t} PROPERTIES LABELS "${A_LABELS}" ENVIRONMENT "${A_ENVIRONMENT}")
  endforeach()
endfunction()

# Unit tests: fast, no real data; these also run under the ASan+UBSan preset in CI.
add_executable(ftd_unit_tests
  mpeg4/test_fapu_faps.cpp
  mpeg4/test_tables.cpp
  mpeg4/test_fap_file.cpp
  mpeg4/test_head_pose_3d.cpp
  mpeg4/test_fap_limits.cpp
  mpeg4/test_pose_free_faps.cpp
  track/test_face_appearance.cpp
  geometry/test_piecewise_affine.cpp
  texture/test_learning.cpp
  texture/test_model_file.cpp
  texture/test_local_model.cpp
  tools/test_annotations.cpp
  tools/test_texture_report.cpp
  track/test_one_euro.cpp
  track/test_face_shape.cpp
  track/test_neutral_calibrator.cpp
  synth/test_synth.cpp
  synth/test_jaw.cpp
  synth/test_mouth.cpp
  synth/test_skin.cpp
  synth/test_ratio_transfer.cpp
  synth/test_head_turn.cpp
  synth/test_lids.cpp
  synth/test_response.cpp
  synth/test_synth_frames.cpp
  face/test_face_features.cpp
  face/test_linear_resample.cpp
)
target_link_libraries(ftd_unit_tests PRIVATE ftd_core ftd_drivers ftd_learning_tools ${LIBSVM_LIBRARY} ZLIB::ZLIB
                      GTest::gtest_main ftd_warnings)
target_include_directories(ftd_unit_tests SYSTEM PRIVATE ${LIBSVM_INCLUDE_DIR})
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/mpeg4/faps.tsv")
  target_compile_definitions(ftd_unit_tests PRIVATE
    FTD_FAPS_TSV="${PROJECT_SOURCE_DIR}/../shared/mpeg4/faps.tsv")
endif()
ftd_add_gtests(ftd_unit_tests LABELS unit SHARDS 2)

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
  track/test_visitors.cpp
)
target_link_libraries(ftd_data_tests PRIVATE ftd_core ftd_drivers dlib::dlib opencv_videoio opencv_imgcodecs
                      GTest::gtest_main ftd_warnings)
target_compile_definitions(ftd_data_tests PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}"
  FTD_SHARED_DATA_DIR="${FTD_SHARED_DATA_DIR}")
gtest_discover_tests(ftd_data_tests PROPERTIES LABELS data DISCOVERY_TIMEOUT 60)

# The shell tests of ftd-puppet have a TIMEOUT of 300 s against a hang: each takes 15-25 s at -O2
# on a quiet machine, but several times that under ASan (label programs) or under load.
# Label programs: the tests that run the real programs (ftd-train, ftd-eval, ftd-synth, ftd-track,
# ftd-probe, ftd-fap, ftd-puppet) on the real clips and portraits, as a user does. CI runs them a
# second time under ASan+UBSan with the unit tests (.ci/run); the asan build preset builds the
# programs and the unit-test executables only, so these must not need another test executable.
# A real model trained from franck.mp4 by the real ftd-train, shared by the tests that need one
# (CTest fixture: runs first, once).
set(FTD_TEST_MODEL "${CMAKE_BINARY_DIR}/test-models/franck.ftd")
add_test(NAME model.train_franck
         COMMAND ftd-train --clip ${FTD_DATA_DIR}/franck.mp4 --out ${FTD_TEST_MODEL}
                 --max-frames 300 --search-seconds 5)
set_tests_properties(model.train_franck PROPERTIES FIXTURES_SETUP franck_model LABELS "data;programs")
# The localised model of the same frames (--regions local): it checks that the real ftd-train
# makes one, and bench_synth's BM_SynthRegions reads it. Label "data" only: no test needs it, and
# trained under ASan (the CI's programs stage) it would cost minutes for what -O2 shows.
set(FTD_TEST_LOCAL_MODEL "${CMAKE_BINARY_DIR}/test-models/franck-local.ftd")
add_test(NAME model.train_franck_local
         COMMAND ftd-train --clip ${FTD_DATA_DIR}/franck.mp4 --out ${FTD_TEST_LOCAL_MODEL}
                 --max-frames 300 --search-seconds 5 --regions local)
set_tests_properties(model.train_franck_local PROPERTIES FIXTURES_SETUP franck_local_model LABELS "data")
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/test-models")

# Tests that need the trained franck model (the fixture above) and the real clips.
add_executable(ftd_model_tests texture/test_learning_franck.cpp)
target_link_libraries(ftd_model_tests PRIVATE ftd_learning_tools GTest::gtest_main ftd_warnings)
target_compile_definitions(ftd_model_tests PRIVATE
  FTD_DATA_DIR="${FTD_DATA_DIR}" FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}"
  FTD_TEST_MODEL="${FTD_TEST_MODEL}")
gtest_discover_tests(ftd_model_tests PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                     DISCOVERY_TIMEOUT 60)

# The learning tools end to end, as a user runs them.
add_test(NAME cli.learning_tools
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/learning_tools.sh $<TARGET_FILE_DIR:ftd-train>
                 ${FTD_DATA_DIR} ${CMAKE_BINARY_DIR}/test-work/learning_tools)
set_tests_properties(cli.learning_tools PROPERTIES LABELS "data;programs")

# Camera drivers and sinks: fast tests over the simulated V4L2 device, small generated clips and
# a fake clock (label unit, also run under ASan+UBSan).
add_executable(ftd_driver_tests
  drivers/test_v4l2_source.cpp
  drivers/test_replay_source.cpp
  drivers/test_faults.cpp
  drivers/test_source_uri.cpp
  drivers/test_libcamera.cpp
  drivers/test_sinks.cpp
  drivers/test_jpeg_encoder.cpp
  drivers/test_frame.cpp
  drivers/test_image_file.cpp
  drivers/test_display.cpp
)
target_link_libraries(ftd_driver_tests PRIVATE ftd_drivers ftd_display ftd_v4l2_sim GTest::gtest_main
                      ftd_warnings)
# libcamera logs every manager start at INFO level; only its errors are of interest in tests.
ftd_add_gtests(ftd_driver_tests LABELS unit threads SHARDS 3 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR"
  OWN_PROCESS LibcameraLog.TheManagersOwnLinesReachTheSinkWithoutColours)

# The drivers on the real clips (label integration): replay of every clip, frame-exact seeking,
# sinks writing franck.mp4 back out. Configured when the data step has run (CI always runs it).
if(EXISTS "${FTD_DATA_DIR}/franck.mp4")
  add_executable(ftd_driver_integration_tests drivers/test_real_clips.cpp)
  target_link_libraries(ftd_driver_integration_tests PRIVATE ftd_drivers GTest::gtest_main
                        ftd_warnings)
  target_compile_definitions(ftd_driver_integration_tests PRIVATE FTD_DATA_DIR="${FTD_DATA_DIR}")
  gtest_discover_tests(ftd_driver_integration_tests DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS integration ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")

  add_test(NAME ftd_probe.capture_replay
           COMMAND ftd-probe --no-libcamera --frames 50
                   --capture "replay:${FTD_DATA_DIR}/franck.mp4?last=49")
  set_tests_properties(ftd_probe.capture_replay PROPERTIES LABELS "integration;programs"
    PASS_REGULAR_EXPRESSION "frames   50 captured \\(BGR24 360x288\\), 0 dropped, 0 timeouts, 0 errors")
else()
  message(STATUS "FTD: ${FTD_DATA_DIR}/franck.mp4 missing: run scripts/fetch-data.sh for the "
                 "real-clip driver tests")
endif()

# ftd-probe on this machine: it lists what there is, says so when there is nothing, exits 0.
add_test(NAME ftd_probe.help COMMAND ftd-probe --help)
set_tests_properties(ftd_probe.help PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "usage: ftd-probe")
add_test(NAME ftd_probe.runs COMMAND ftd-probe)
set_tests_properties(ftd_probe.runs PROPERTIES LABELS unit)
add_test(NAME ftd_probe.says_no_devices COMMAND ftd-probe)
set_tests_properties(ftd_probe.says_no_devices PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "V4L2: no video devices \\(/dev/video\\* absent\\)\nlibcamera v[0-9][0-9.]*(\\+[^:\n]*)?: no cameras")
add_test(NAME ftd_probe.lists_a_device COMMAND ftd-probe --simulate --no-libcamera)
set_tests_properties(ftd_probe.lists_a_device PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "/dev/video0: FTD Simulated Camera \\(driver ftd-sim[^\n]*\n    capabilities: video-capture streaming\n    YUYV 'YUYV 4:2:2': 320x240 @ 30, 15 fps; 640x480 @ 30, 15 fps; 1280x720 @ 10, 5 fps")
add_test(NAME ftd_probe.capture_simulated
         COMMAND ftd-probe --simulate --no-libcamera --frames 20
                 --capture "v4l2:/dev/video0?format=mjpeg&width=320&height=240&faults=drop@5")
set_tests_properties(ftd_probe.capture_simulated PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "frames   20 captured \\(MJPEG 320x240\\), 1 dropped, 0 timeouts, 0 errors")
add_test(NAME ftd_probe.capture_absent COMMAND ftd-probe --no-libcamera --capture v4l2:/dev/video99)
set_tests_properties(ftd_probe.capture_absent PROPERTIES LABELS unit WILL_FAIL TRUE)
add_test(NAME ftd_probe.capture_absent_message COMMAND ftd-probe --no-libcamera --capture v4l2:/dev/video99)
set_tests_properties(ftd_probe.capture_absent_message PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "not found: source: v4l2:/dev/video99: v4l2 /dev/video99: no such video device")
add_test(NAME ftd_probe.bad_uri COMMAND ftd-probe --no-libcamera --capture "v4l2:/dev/video0?fps=abc")
set_tests_properties(ftd_probe.bad_uri PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "source: v4l2:/dev/video0\\?fps=abc: 'fps' expects a number, got 'abc'")

# ftd-track: its errors (no model or clip needed: the source is checked first) ...
add_test(NAME ftd_track.missing_source
         COMMAND ftd-track --source /nonexistent/clip.mp4 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/x.fap)
set_tests_properties(ftd_track.missing_source PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "ftd-track: source: replay:/nonexistent/clip.mp4: replay: no such file or folder")
add_test(NAME ftd_track.absent_camera
         COMMAND ftd-track --source v4l2:/dev/video0 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/x.fap)
set_tests_properties(ftd_track.absent_camera PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "v4l2 /dev/video0: no such video device")
add_test(NAME ftd_track.not_a_video
         COMMAND ftd-track --source ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap
                 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/x.fap)
set_tests_properties(ftd_track.not_a_video PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "smile.fap is not a video")
add_test(NAME ftd_track.bad_pick
         COMMAND ftd-track --source x.mp4 --out-fap x.fap --pick sideways)
set_tests_properties(ftd_track.bad_pick PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--pick: expected largest or central, got 'sideways'")
add_test(NAME ftd_track.bad_fov
         COMMAND ftd-track --source x.mp4 --out-fap x.fap --fov 200)
set_tests_properties(ftd_track.bad_fov PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--fov: expected a number in \\[0, 179\\], got '200'")
# ... and a real clip through a replay URI: a .fap that ftd-fap accepts, with FAPs in it.
add_test(NAME ftd_track.franck_fap
         COMMAND ftd-track --source "replay:${FTD_DATA_DIR}/franck.mp4?realtime=0" --max-frames 72
                 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/franck72.fap
                 --out-json ${CMAKE_CURRENT_BINARY_DIR}/franck72.json)
set_tests_properties(ftd_track.franck_fap PROPERTIES LABELS "data;programs" FIXTURES_SETUP franck_fap
  PASS_REGULAR_EXPRESSION "72 frames, face in 72 \\(100.0%\\), FAPs in [1-9][0-9]")
add_test(NAME ftd_track.franck_fap_valid
         COMMAND ftd-fap --check ${CMAKE_CURRENT_BINARY_DIR}/franck72.fap)
set_tests_properties(ftd_track.franck_fap_valid PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_fap
  PASS_REGULAR_EXPRESSION "valid .fap 2.1, 72 frames")
add_test(NAME ftd_track.franck_fap_summary
         COMMAND ftd-fap ${CMAKE_CURRENT_BINARY_DIR}/franck72.fap)
set_tests_properties(ftd_track.franck_fap_summary PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_fap
  PASS_REGULAR_EXPRESSION "50 +head_roll")
# ... and a source that goes silent (the fault injector's stall, for 10 minutes after frame 10):
# ftd-track stops at its frame time limit, naming it and its flag, instead of waiting for ever.
add_test(NAME ftd_track.source_stalls
         COMMAND ftd-track --source "replay:${FTD_DATA_DIR}/franck.mp4?realtime=0&faults=stall=600s@10"
                 --frame-timeout-ms 300 --out-fap ${CMAKE_CURRENT_BINARY_DIR}/stalled.fap)
set_tests_properties(ftd_track.source_stalls PROPERTIES LABELS "data;programs" TIMEOUT 60
  PASS_REGULAR_EXPRESSION "franck.mp4: no frame within 300 ms \\(--frame-timeout-ms raises the limit\\); stopping after 10 frames")

# The firmware (ftd-puppet's library): config table, queue, state machine, metrics, FAP outputs,
# the HTTP server on 127.0.0.1, and the pipeline on small generated clips with a Renderer test
# double (label unit, also under ASan+UBSan).
add_executable(ftd_firmware_tests
  firmware/test_config.cpp
  firmware/test_pipeline_parts.cpp
  firmware/test_http_request.cpp
  firmware/test_http_server.cpp
  firmware/test_listen_socket.cpp
  firmware/test_daemon.cpp
  firmware/test_daemon_threads.cpp
  firmware/test_video_recorder.cpp
)
target_link_libraries(ftd_firmware_tests PRIVATE ftd_firmware opencv_videoio GTest::gtest_main
                      ftd_warnings)
target_compile_definitions(ftd_firmware_tests PRIVATE FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}"
                           FTD_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
                           FTD_PROJECT_VERSION="${PROJECT_VERSION}")
# The firmware's and the drivers' tests run threads of our own (the daemon's stages, the HTTP
# server, the queues, the sources' reader threads), so they also carry the label threads: the
# ThreadSanitizer preset runs those. Three count the frames of a real-time replay, which TSan's
# slowdown makes skip; DaemonThreads.* runs the same paths (unplug, reload, viewers, stop)
# without counting.
ftd_add_gtests(ftd_firmware_tests LABELS unit threads SHARDS 6 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR"
  SKIP_UNDER_TSAN Daemon.ReplayWithAnUnplugAndReturn Daemon.ASlowStageDropsOldFramesInsteadOfFallingBehind
                  Daemon.AFailedReloadKeepsTheRunningSetup)

# The daemon with the real synthesis on the real clips (label data): the state sequence on cap13
# with the camera covered, and ftd-puppet as a user and systemd run it (bad configs, routes,
# SIGHUP, SIGTERM), and the status page in headless Chromium.
if(EXISTS "${FTD_DATA_DIR}/cap13_edit2.mp4")
  add_executable(ftd_firmware_data_tests firmware/test_daemon_clip.cpp)
  target_link_libraries(ftd_firmware_data_tests PRIVATE ftd_firmware_renderer ftd_firmware
                        opencv_videoio GTest::gtest_main ftd_warnings)
  target_compile_definitions(ftd_firmware_data_tests PRIVATE FTD_DATA_DIR="${FTD_DATA_DIR}"
                             FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}" FTD_TEST_MODEL="${FTD_TEST_MODEL}")
  gtest_discover_tests(ftd_firmware_data_tests DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS data FIXTURES_REQUIRED franck_model ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")

  # The fault matrix: each fault of the injector under the daemon on cap13 (the real tracker,
  # the Renderer test double), with its expected behaviour (tests/firmware/README.md).
  add_executable(ftd_fault_matrix_tests firmware/test_fault_matrix.cpp)
  target_link_libraries(ftd_fault_matrix_tests PRIVATE ftd_firmware GTest::gtest_main ftd_warnings)
  target_compile_definitions(ftd_fault_matrix_tests PRIVATE FTD_DATA_DIR="${FTD_DATA_DIR}"
                             FTD_DLIB_LANDMARKS="${FTD_DLIB_LANDMARKS}")
  gtest_discover_tests(ftd_fault_matrix_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "fault_matrix."
    PROPERTIES LABELS "data;fault" TIMEOUT 120 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")

  # systemd's side of a reload: watchdog pings go on while it loads, a stop during it is prompt.
  add_executable(ftd_notify_sink support/notify_sink.cpp)
  add_test(NAME cli.ftd_puppet_reload
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/reload.sh ${CMAKE_BINARY_DIR} ${FTD_DATA_DIR}
                   ${FTD_TEST_MODEL} ${CMAKE_BINARY_DIR}/test-work/reload)
  set_tests_properties(cli.ftd_puppet_reload PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                       TIMEOUT 300 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")

  # kill -9: the .fap.part reads, the next run removes the dead run's video temporary.
  add_test(NAME cli.ftd_puppet_crash_outputs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/crash_outputs.sh ${CMAKE_BINARY_DIR} ${FTD_DATA_DIR}
                   ${FTD_TEST_MODEL} ${CMAKE_BINARY_DIR}/test-work/crash_outputs)
  set_tests_properties(cli.ftd_puppet_crash_outputs PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                       TIMEOUT 300 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")

  add_test(NAME cli.ftd_puppet
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/ftd_puppet.sh $<TARGET_FILE_DIR:ftd-puppet>
                   ${FTD_DATA_DIR} ${FTD_TEST_MODEL} ${CMAKE_BINARY_DIR}/test-work/ftd_puppet)
  set_tests_properties(cli.ftd_puppet PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                       TIMEOUT 300 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
endif()

# Every program's --version/-h/--help/--, every script's --help, ftd-puppet --check on each bad
# setting (exit 2, the value named), and the journal priorities on every log line.
if(EXISTS "${FTD_DATA_DIR}/cap13_edit2.mp4")
  add_test(NAME cli.conventions
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/conventions.sh ${CMAKE_BINARY_DIR}
                   ${PROJECT_VERSION} ${PROJECT_SOURCE_DIR} ${FTD_DATA_DIR} ${FTD_TEST_MODEL}
                   ${CMAKE_BINARY_DIR}/test-work/conventions)
  set_tests_properties(cli.conventions PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                       TIMEOUT 400)
endif()

# The soak (scripts/soak.sh), short: ftd-puppet for 90 s on a looping cap13 with mild faults;
# RSS, fds, threads and latency must not grow after the warm-up. Run alone, so that the other
# tests' load does not move its latency (a long soak is run by hand: scripts/soak.sh 8h). The
# p99 slack is wider than the script's default: on a developer's machine shared with other builds
# one window's p99 went from 20 ms to 150-800 ms for a while; 2 x + 150 ms still fails a live path
# that falls behind, which the bounded queues are there to prevent.
if(EXISTS "${FTD_DATA_DIR}/cap13_edit2.mp4")
  add_test(NAME soak.ftd_puppet_90s
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh 90s --build-dir ${CMAKE_BINARY_DIR}
                   --model ${FTD_TEST_MODEL} --out ${CMAKE_BINARY_DIR}/test-work/soak
                   --p99-slack-ms 150)
  set_tests_properties(soak.ftd_puppet_90s PROPERTIES LABELS "data;soak" FIXTURES_REQUIRED franck_model
                       RUN_SERIAL TRUE TIMEOUT 180 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
endif()
# Its judgement on recorded CSVs: a steady run passes, one where everything grows fails on each.
add_test(NAME soak.judge_steady
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh --check ${CMAKE_CURRENT_SOURCE_DIR}/data/soak/steady.csv --warmup 10)
add_test(NAME soak.judge_growth
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh --check ${CMAKE_CURRENT_SOURCE_DIR}/data/soak/grows.csv --warmup 10)
set_tests_properties(soak.judge_steady soak.judge_growth PROPERTIES LABELS "unit;soak")
set_tests_properties(soak.judge_growth PROPERTIES WILL_FAIL TRUE)
add_test(NAME soak.judge_growth_reasons
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh --check ${CMAKE_CURRENT_SOURCE_DIR}/data/soak/grows.csv --warmup 10)
set_tests_properties(soak.judge_growth_reasons PROPERTIES LABELS "unit;soak" PASS_REGULAR_EXPRESSION
  "FAIL: RSS grew by 21.9 MiB.*FAIL: open fds grew from 9 to 10.*FAIL: threads grew from 10 to 11.*FAIL: latency p99 drifted from 45.0 ms to 290.0 ms")

if(EXISTS "${FTD_DATA_DIR}/cap13_edit2.mp4")
  add_test(NAME cli.status_page
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/status_page.sh $<TARGET_FILE_DIR:ftd-puppet>
                   ${FTD_DATA_DIR} ${FTD_TEST_MODEL} ${CMAKE_BINARY_DIR}/test-work/status_page)
  set_tests_properties(cli.status_page PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                       TIMEOUT 300 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
  # The avatar on the kiosk's own screen (Xvfb, SDL's x11 driver) and the operator's controls.
  add_test(NAME cli.kiosk_screen
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/kiosk_screen.sh $<TARGET_FILE_DIR:ftd-puppet>
                   ${FTD_DATA_DIR} ${FTD_TEST_MODEL} ${CMAKE_BINARY_DIR}/test-work/kiosk_screen)
  set_tests_properties(cli.kiosk_screen PROPERTIES LABELS data FIXTURES_REQUIRED franck_model
                       TIMEOUT 300 ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
endif()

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
# CTest puts a cross build's emulator (qemu, the arm64 preset) before a command that is a target;
# a shell line that starts one puts it there itself.
string(JOIN " " FTD_RUN ${CMAKE_CROSSCOMPILING_EMULATOR})
add_test(NAME ftd_synth.help COMMAND ftd-synth --help)
set_tests_properties(ftd_synth.help PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "--drive VIDEO")
add_test(NAME ftd_synth.usage_exit_2 COMMAND sh -c "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t; test $? -eq 2")
set_tests_properties(ftd_synth.usage_exit_2 PROPERTIES LABELS unit)
add_test(NAME ftd_synth.liu_needs_drive COMMAND sh -c
         "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --method liu 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.liu_needs_drive PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "needs the performer")
add_test(NAME ftd_synth.bad_ratio_limits COMMAND sh -c
         "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --ratio-limits 2,3 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.bad_ratio_limits PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "--ratio-limits")
add_test(NAME ftd_synth.bad_head_bounds COMMAND sh -c
         "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --head-yaw 40 2>&1; test $? -eq 2 && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --head-pitch -1 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.bad_head_bounds PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--head-yaw: expected a number in \\[0, 30\\], got '40'.*--head-pitch: expected a number in \\[0, 30\\], got '-1'")
add_test(NAME ftd_synth.bad_pose COMMAND sh -c
         "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t --drive v --out o --pose 3D 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.bad_pose PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--pose: expected 3d, 3d-rigid or 2d, got '3D'")
add_test(NAME ftd_synth.bad_response COMMAND sh -c
         "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model m --target t --faps f --out o --response on 2>&1; test $? -eq 2")
set_tests_properties(ftd_synth.bad_response PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "--response: 'on' is not auto or off")
set(SYNTH_OUT "${CMAKE_CURRENT_BINARY_DIR}/synth-out")
add_test(NAME ftd_synth.missing_target_exit_1 COMMAND sh -c
         "${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target /nonexistent.png --faps ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap --out ${SYNTH_OUT}/none 2>&1; test $? -eq 1")
set_tests_properties(ftd_synth.missing_target_exit_1 PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "--target: /nonexistent.png: cannot open")
# Every program that takes a picture, on a 1x1, a 0x0 and an oversized one (tests/data/images).
add_test(NAME cli.bad_images
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_images.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/images ${FTD_DATA_DIR} ${FTD_TEST_MODEL}
                 ${CMAKE_BINARY_DIR}/test-work/bad_images)
set_tests_properties(cli.bad_images PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model TIMEOUT 300
                     ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
add_test(NAME ftd_synth.fap_file_to_pngs COMMAND sh -c
         "rm -rf ${SYNTH_OUT}/smile && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --faps ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap --out ${SYNTH_OUT}/smile --sheet ${SYNTH_OUT}/smile.png && test -s ${SYNTH_OUT}/smile/frame_000002.png && test ! -e ${SYNTH_OUT}/smile/frame_000003.png && test -s ${SYNTH_OUT}/smile.png")
set_tests_properties(ftd_synth.fap_file_to_pngs PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "3 frames at 25.00 fps")
add_test(NAME ftd_synth.drive_video_to_avi COMMAND sh -c
         "rm -f ${SYNTH_OUT}/drive.avi && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --drive ${FTD_DATA_DIR}/franck.mp4 --first-frames 48 --out ${SYNTH_OUT}/drive.avi --sheet ${SYNTH_OUT}/drive.png --compare --sheet-rows 4 && test -s ${SYNTH_OUT}/drive.avi && test -s ${SYNTH_OUT}/drive.png")
set_tests_properties(ftd_synth.drive_video_to_avi PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "48 frames at 24.00 fps")
# The response gains (core/synth/response.hpp): measured and reported by default, all 1 with
# --response off.
add_test(NAME ftd_synth.response_gains COMMAND sh -c
         "rm -rf ${SYNTH_OUT}/response && mkdir -p ${SYNTH_OUT}/response && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --faps ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap --out ${SYNTH_OUT}/response/auto --json > ${SYNTH_OUT}/response-auto.json && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --faps ${CMAKE_CURRENT_SOURCE_DIR}/data/smile.fap --out ${SYNTH_OUT}/response/off --response off --json > ${SYNTH_OUT}/response-off.json && python3 -c \"import json,sys; a=json.load(open(sys.argv[1]))['response']; o=json.load(open(sys.argv[2]))['response']; assert set(a)=={'brows','mouth_width','mouth_corners','lips_apart','jaw','lids_raised'}, a; assert all(1<=v['gain']<=1.5 for v in a.values()), a; assert any(v['gain']>1 for v in a.values()), a; assert all(v['gain']==1 and v['read']==0 for v in o.values()), o; print('response gains ok')\" ${SYNTH_OUT}/response-auto.json ${SYNTH_OUT}/response-off.json")
set_tests_properties(ftd_synth.response_gains PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "response gains ok")
# The follow report of a driven portrait: follow.json with every feature, the performer's rest
# frame (the sheet opens with it), the plot and the sheet.
add_test(NAME ftd_synth.follow_report COMMAND sh -c
         "rm -rf ${SYNTH_OUT}/follow && mkdir -p ${SYNTH_OUT}/follow && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --drive ${FTD_DATA_DIR}/franck.mp4 --first-frames 40 --stride 2 --out ${SYNTH_OUT}/follow/avatar.avi --report ${SYNTH_OUT}/follow && test -s ${SYNTH_OUT}/follow/follow.png && test -s ${SYNTH_OUT}/follow/follow_sheet.png && python3 -c \"import json,sys; j=json.load(open(sys.argv[1])); f=j['features']; assert j['rest_frame']==0, j['rest_frame']; assert len(f)==12 and all(abs(v['r'])<=1 for v in f.values() if v['r'] is not None), f; assert j['pairs']>=15, j['pairs']; assert all('gain' in v['asked'] and 'gain' in v['read'] for v in f.values()), f; assert len(j['series']['eye_both']['asked'])==j['frames']; print('follow report ok')\" ${SYNTH_OUT}/follow/follow.json")
set_tests_properties(ftd_synth.follow_report PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "follow report ok")
# Where the performer's face is lost (ten black frames in franck's first 48), the avatar eases to
# rest and the follow report leaves those pairs out of its r and gain (the performer's series is
# null there, the avatar's is not): a held performer frame measured in their place would be a
# frozen performer against a moving avatar.
add_test(NAME ftd_synth.follow_report_skips_a_lost_face COMMAND sh -c
         "rm -rf ${SYNTH_OUT}/lost && mkdir -p ${SYNTH_OUT}/lost && ffmpeg -v error -y -i ${FTD_DATA_DIR}/franck.mp4 -frames:v 48 -vf \"drawbox=x=0:y=0:w=iw:h=ih:color=black:t=fill:enable='between(n,20,29)'\" -c:v mjpeg -q:v 3 ${SYNTH_OUT}/lost/clip.avi && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --drive ${SYNTH_OUT}/lost/clip.avi --out ${SYNTH_OUT}/lost/avatar.avi --report ${SYNTH_OUT}/lost && python3 -c \"import json,sys; j=json.load(open(sys.argv[1])); p=j['series']['eye_both']['performer']; a=j['series']['eye_both']['avatar']; assert j['frames']==48, j['frames']; lost=[i for i,v in enumerate(p) if v is None]; assert lost==list(range(20,30)), lost; assert all(a[i] is not None for i in lost), a; assert j['pairs']<=38, j['pairs']; print('lost face left out')\" ${SYNTH_OUT}/lost/follow.json")
set_tests_properties(ftd_synth.follow_report_skips_a_lost_face PROPERTIES LABELS "data;programs" FIXTURES_REQUIRED franck_model
                     PASS_REGULAR_EXPRESSION "lost face left out")
# A wink narrows that eye on the avatar, not both (issue 12): d3's performer narrows one eye,
# then the other, in her first 60 frames; the Mona Lisa follows (tests/cli/wink_follows.py).
if(EXISTS "${FTD_SHARED_DATA_DIR}/clips/d3_woman_frown_wink_surprise.mp4")
  add_test(NAME ftd_synth.wink_follows_one_eye COMMAND sh -c
           "rm -rf ${SYNTH_OUT}/wink && mkdir -p ${SYNTH_OUT}/wink && ${FTD_RUN} $<TARGET_FILE:ftd-synth> --model ${FTD_TEST_MODEL} --target ${FTD_DATA_DIR}/joconde.jpg --drive ${FTD_SHARED_DATA_DIR}/clips/d3_woman_frown_wink_surprise.mp4 --first-frames 60 --out ${SYNTH_OUT}/wink/avatar.avi --report ${SYNTH_OUT}/wink && python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/wink_follows.py ${SYNTH_OUT}/wink/follow.json")
  set_tests_properties(ftd_synth.wink_follows_one_eye PROPERTIES LABELS "data" FIXTURES_REQUIRED franck_model
                       PASS_REGULAR_EXPRESSION "wink follows")
endif()
file(MAKE_DIRECTORY "${SYNTH_OUT}")

# CTest starts the costliest ready tests first, but on a clean clone (CI) it has no timings of its
# own: these two, the longest runs of the real programs (30 s of CPU each at -O2, 2-3x that
# under ASan), would otherwise start in declaration order and could finish alone at the end.
set_tests_properties(cli.learning_tools cli.bad_images PROPERTIES COST 100)
add_subdirectory(fuzz)
