# Run at install time (install(CODE), cmake/packaging.cmake), as dh_strip does for Debian:
#   FTD_SPLIT_MODE=debug: the debug information of FTD_SPLIT_FILE (the unstripped program in the
#     build tree) into FTD_SPLIT_ROOT/.build-id/xx/yyyy.debug, compressed (the -dbg package);
#   FTD_SPLIT_MODE=strip: FTD_SPLIT_FILE (the installed copy) stripped like dh_strip does
#     (--strip-unneeded, no .comment/.note), keeping its build-id note so gdb finds the
#     .debug file of the -dbg package.
if(NOT CMAKE_OBJCOPY OR NOT CMAKE_STRIP OR NOT CMAKE_READELF)
  message(FATAL_ERROR "split-debug: objcopy, strip and readelf are needed (binutils)")
endif()
if(FTD_SPLIT_MODE STREQUAL "debug")
  execute_process(COMMAND env LC_ALL=C ${CMAKE_READELF} -n "${FTD_SPLIT_FILE}"
                  OUTPUT_VARIABLE notes RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR NOT notes MATCHES "Build ID: ([0-9a-f][0-9a-f])([0-9a-f]+)")
    message(FATAL_ERROR "split-debug: ${FTD_SPLIT_FILE} has no build-id note")
  endif()
  set(out "${FTD_SPLIT_ROOT}/.build-id/${CMAKE_MATCH_1}/${CMAKE_MATCH_2}.debug")
  get_filename_component(dir "${out}" DIRECTORY)
  file(MAKE_DIRECTORY "${dir}")
  execute_process(COMMAND ${CMAKE_OBJCOPY} --only-keep-debug --compress-debug-sections
                          "${FTD_SPLIT_FILE}" "${out}" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "split-debug: objcopy --only-keep-debug ${FTD_SPLIT_FILE} failed")
  endif()
  file(CHMOD "${out}" PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
elseif(FTD_SPLIT_MODE STREQUAL "strip")
  execute_process(COMMAND ${CMAKE_STRIP} --remove-section=.comment --remove-section=.note
                          --strip-unneeded "${FTD_SPLIT_FILE}" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "split-debug: strip ${FTD_SPLIT_FILE} failed")
  endif()
else()
  message(FATAL_ERROR "split-debug: FTD_SPLIT_MODE is debug or strip, got '${FTD_SPLIT_MODE}'")
endif()
