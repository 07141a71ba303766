# Fuzz targets (tests/fuzz/README.md): one source per target, each defining
# LLVMFuzzerTestOneInput. With FTD_FUZZ (the fuzz preset, clang) they link libFuzzer; otherwise
# each is linked with replay_main.cpp into a program that runs the target on every file of its
# seed corpus and its saved crash inputs, registered as a unit test (and so also run under ASan).
set(FTD_FUZZ_TARGETS model model_payload fap config frame http fault_spec source_uri fap_packet
    image_header)
set(FTD_FUZZ_LIBS_model ftd_core)
set(FTD_FUZZ_LIBS_model_payload ftd_core)
set(FTD_FUZZ_LIBS_fap ftd_core)
set(FTD_FUZZ_LIBS_config ftd_firmware)
set(FTD_FUZZ_LIBS_frame ftd_drivers)
set(FTD_FUZZ_LIBS_http ftd_firmware)
set(FTD_FUZZ_LIBS_fault_spec ftd_drivers)
set(FTD_FUZZ_LIBS_source_uri ftd_drivers)
set(FTD_FUZZ_LIBS_fap_packet ftd_firmware)
set(FTD_FUZZ_LIBS_image_header ftd_drivers)

# The replay main is compiled once for all ten targets (it was once per target: ten compiles of
# the same file in each build of CI, ~5 s each on a cold cache).
if(NOT FTD_FUZZ)
  add_library(ftd_fuzz_replay_main OBJECT replay_main.cpp)
  target_link_libraries(ftd_fuzz_replay_main PRIVATE ftd_warnings)
endif()
foreach(t IN LISTS FTD_FUZZ_TARGETS)
  if(FTD_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${t} fuzz_${t}.cpp $<TARGET_OBJECTS:ftd_fuzz_replay_main>)
    foreach(dir corpus regressions)
      if(NOT EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${t}")
        message(FATAL_ERROR "tests/fuzz/${dir}/${t} missing (keep at least one file)")
      endif()
    endforeach()
    add_test(NAME fuzz_replay.${t}
             COMMAND fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(fuzz_replay.${t} PROPERTIES LABELS unit
                         ENVIRONMENT "LIBCAMERA_LOG_LEVELS=*:ERROR")
  endif()
  target_link_libraries(fuzz_${t} PRIVATE ${FTD_FUZZ_LIBS_${t}} ftd_warnings)
endforeach()

# The generator of the binary seeds (not a test; run by hand when a format changes).
if(NOT FTD_FUZZ)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE ftd_core ftd_drivers opencv_imgcodecs ftd_warnings)
endif()
