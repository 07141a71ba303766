# Installation and the Debian packages (scripts/package.sh: build/release/*.deb, then lintian).
#
# Three packages from one build (CPack components):
#   ftd       the kiosk: ftd-puppet (the daemon), ftd-probe (is the camera there?), the config
#             in /etc/ftd-puppet, the systemd unit, the maintainer scripts;
#   ftd-tools the offline programs (ftd-train, ftd-eval, ftd-synth, ftd-track, ftd-fap): a kiosk
#             does not need them, a workstation that trains models needs no daemon, no system
#             user and no unit;
#   ftd-dbg   the programs' debug information (/usr/lib/debug/.build-id/..., found by gdb through
#             the build-id note that stays in the stripped programs).
# Binaries are stripped the way dh_strip does (cmake/split-debug.cmake); man pages come from each
# program's --help (help2man); the compiler and linker flags come from dpkg-buildflags
# (scripts/package.sh passes them). A cross build (scripts/cross-arm64.sh) makes one package
# `ftd` with everything, as before (its programs cannot run here to write man pages, and its
# Depends are worked out against the sysroot for one package).

include(GNUInstallDirs)

set(FTD_DEB_RELEASE "1" CACHE STRING "Debian revision of the packages (VERSION-RELEASE)")
set(FTD_DEB_VERSION "${PROJECT_VERSION}-${FTD_DEB_RELEASE}")

# The Maintainer field. Default: Debian's DEBFULLNAME/DEBEMAIL, else the source tree's git
# identity (the people who build it answer for it); scripts/package.sh --maintainer sets it.
set(FTD_PACKAGE_MAINTAINER "" CACHE STRING "Maintainer of the .deb packages: 'Name <email>'")
if(NOT FTD_PACKAGE_MAINTAINER)
  if(DEFINED ENV{DEBFULLNAME} AND DEFINED ENV{DEBEMAIL})
    set(_maint "$ENV{DEBFULLNAME} <$ENV{DEBEMAIL}>")
  else()
    find_program(_git git)
    if(_git)
      execute_process(COMMAND ${_git} -C ${PROJECT_SOURCE_DIR} config user.name
                      OUTPUT_VARIABLE _name OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      execute_process(COMMAND ${_git} -C ${PROJECT_SOURCE_DIR} config user.email
                      OUTPUT_VARIABLE _email OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      if(_name AND _email)
        set(_maint "${_name} <${_email}>")
      endif()
    endif()
  endif()
  if(NOT _maint)
    set(_maint "FTD maintainers <root@localhost>")
    message(STATUS "FTD: no DEBFULLNAME/DEBEMAIL or git identity: set FTD_PACKAGE_MAINTAINER "
                   "(scripts/package.sh --maintainer) before publishing a package")
  endif()
  set(FTD_PACKAGE_MAINTAINER "${_maint}" CACHE STRING
      "Maintainer of the .deb packages: 'Name <email>'" FORCE)
endif()
if(NOT FTD_PACKAGE_MAINTAINER MATCHES "^[^<>]+ <[^<>@ ]+@[^<> ]+>$")
  message(FATAL_ERROR "FTD_PACKAGE_MAINTAINER: expected 'Name <email>', got '${FTD_PACKAGE_MAINTAINER}'")
endif()

if(NOT TARGET ftd-puppet)
  return()
endif()

set(_components daemon tools)
set(_split ON)
if(CMAKE_CROSSCOMPILING)
  set(_split OFF)
endif()
# Both ON in scripts/package.sh only: the dev and sanitizer builds need neither.
option(FTD_MAN_PAGES "Write man pages from the programs' --help with help2man" OFF)
option(FTD_SPLIT_DEBUG "Strip the installed programs, their debug information to the ftd-dbg package"
       OFF)

set(FTD_DAEMON_PROGRAMS ftd-puppet ftd-probe)
set(FTD_TOOL_PROGRAMS ftd-train ftd-eval ftd-synth ftd-track ftd-fap)
# help2man's NAME line for each.
set(_name_ftd-puppet "the FTD kiosk daemon: camera, face tracking, FAPs, facial texture driving")
set(_name_ftd-probe "list the cameras and test-capture a frame source")
set(_name_ftd-train "learn a facial texture driving model from performer clips")
set(_name_ftd-eval "evaluate the FTD method on a held-out part of a performer clip")
set(_name_ftd-synth "drive a portrait with FAPs through an FTD model")
set(_name_ftd-track "run the live face tracker on a clip")
set(_name_ftd-fap "summarise or check an MPEG-4 .fap file")

install(FILES config/ftd-puppet.json DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/ftd-puppet COMPONENT daemon)
install(FILES config/ftd-puppet.service DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system
        COMPONENT daemon)
install(FILES config/README.md DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/ftd
        RENAME config-README.md COMPONENT daemon)

# copyright and changelog in each package's doc folder (Debian policy 12.5, 12.7).
configure_file(config/debian/changelog.in ${CMAKE_BINARY_DIR}/debian/changelog.Debian @ONLY)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/debian/changelog.Debian.gz
                   COMMAND gzip -9nfk ${CMAKE_BINARY_DIR}/debian/changelog.Debian
                   DEPENDS ${CMAKE_BINARY_DIR}/debian/changelog.Debian VERBATIM)
set(_docs ${CMAKE_BINARY_DIR}/debian/changelog.Debian.gz)
foreach(pkg IN ITEMS ftd:daemon ftd-tools:tools ftd-dbg:debug)
  string(REPLACE ":" ";" pc "${pkg}")
  list(GET pc 0 p)
  list(GET pc 1 c)
  if(NOT _split AND NOT p STREQUAL "ftd")
    continue()
  endif()
  install(FILES config/debian/copyright ${CMAKE_BINARY_DIR}/debian/changelog.Debian.gz
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/${p} COMPONENT ${c})
endforeach()

if(FTD_MAN_PAGES)
  find_program(HELP2MAN help2man REQUIRED)
  foreach(prog IN LISTS FTD_DAEMON_PROGRAMS FTD_TOOL_PROGRAMS)
    set(page ${CMAKE_BINARY_DIR}/man/${prog}.1)
    add_custom_command(OUTPUT ${page}.gz
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/man
      COMMAND ${HELP2MAN} --no-info --section 1 --name "${_name_${prog}}"
              --output ${page} $<TARGET_FILE:${prog}>
      COMMAND gzip -9nf ${page}
      DEPENDS ${prog} VERBATIM)
    list(APPEND _docs ${page}.gz)
    if(prog IN_LIST FTD_DAEMON_PROGRAMS)
      install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT daemon)
    else()
      install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT tools)
    endif()
  endforeach()
endif()
add_custom_target(ftd_package_docs ALL DEPENDS ${_docs})

if(FTD_SPLIT_DEBUG)
  foreach(prog IN LISTS FTD_DAEMON_PROGRAMS FTD_TOOL_PROGRAMS)
    set(c tools)
    if(prog IN_LIST FTD_DAEMON_PROGRAMS)
      set(c daemon)
    endif()
    set(vars "set(CMAKE_OBJCOPY \"${CMAKE_OBJCOPY}\")\nset(CMAKE_STRIP \"${CMAKE_STRIP}\")\nset(CMAKE_READELF \"${CMAKE_READELF}\")\n")
    install(CODE "${vars}set(FTD_SPLIT_MODE strip)\nset(FTD_SPLIT_FILE \"\$ENV{DESTDIR}${CMAKE_INSTALL_FULL_BINDIR}/${prog}\")\ninclude(\"${PROJECT_SOURCE_DIR}/cmake/split-debug.cmake\")"
            COMPONENT ${c})
    install(CODE "${vars}set(FTD_SPLIT_MODE debug)\nset(FTD_SPLIT_FILE \"$<TARGET_FILE:${prog}>\")\nset(FTD_SPLIT_ROOT \"\$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/lib/debug\")\ninclude(\"${PROJECT_SOURCE_DIR}/cmake/split-debug.cmake\")"
            COMPONENT debug)
  endforeach()
endif()

set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "ftd")
set(CPACK_PACKAGE_VENDOR "FTD project")
set(CPACK_PACKAGE_CONTACT "${FTD_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${FTD_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_DEBIAN_PACKAGE_RELEASE "${FTD_DEB_RELEASE}")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "video")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(_daemon_description "facial texture driving kiosk daemon (camera to avatar)
ftd-puppet watches a performer through a camera (V4L2 or libcamera), tracks
the face, turns its expressions into MPEG-4 facial animation parameters and
shows a stored portrait making those expressions, with the wrinkles and
shading they bring (facial texture driving learned by support vector
regression). The avatar is served over HTTP as an MJPEG stream with a status
page, metrics and health checks, and can be recorded or sent to another
device as a UDP stream of FAPs.
.
This package holds the daemon, its configuration in /etc/ftd-puppet, a
hardened systemd unit running it as the system user ftd-puppet, and
ftd-probe, which lists the cameras and test-captures from them.")
set(_tools_description "offline tools of the FTD facial texture driving kiosk
Programs that make and check what the ftd-puppet kiosk daemon runs on:
ftd-train learns a model from performer clips, ftd-eval measures it on
held-out frames, ftd-synth drives a portrait with FAPs or a video, ftd-track
runs the face tracker on a clip, and ftd-fap summarises or checks .fap files.
They run on a workstation; a kiosk needs only the ftd package.")
set(_debug_description "debug symbols of the FTD kiosk programs
The debug information of ftd-puppet, ftd-probe and the offline tools of
ftd-tools, in /usr/lib/debug/.build-id, for gdb and for symbolised crash
reports. Not needed to run anything.")

# The runtime libraries come from dpkg-shlibdeps (libopencv-*406, libdlib19.1, libsvm3,
# libsystemd0, libcamera0.0.3, ...); the 68-point predictor and adduser are data and scripts.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(_control "${PROJECT_SOURCE_DIR}/config/debian")
if(_split)
  set(CPACK_DEB_COMPONENT_INSTALL ON)
  set(CPACK_COMPONENTS_ALL daemon tools)
  if(FTD_SPLIT_DEBUG)
    list(APPEND CPACK_COMPONENTS_ALL debug)
  endif()
  set(CPACK_DEBIAN_DAEMON_PACKAGE_NAME "ftd")
  set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME "ftd-tools")
  set(CPACK_DEBIAN_DEBUG_PACKAGE_NAME "ftd-dbg")
  set(CPACK_DEBIAN_DAEMON_DESCRIPTION "${_daemon_description}")
  set(CPACK_DEBIAN_TOOLS_DESCRIPTION "${_tools_description}")
  set(CPACK_DEBIAN_DEBUG_DESCRIPTION "${_debug_description}")
  set(CPACK_DEBIAN_DAEMON_PACKAGE_DEPENDS "libdlib-data, adduser")
  set(CPACK_DEBIAN_TOOLS_PACKAGE_DEPENDS "libdlib-data")
  # ftd 0.1.0 (one package) held the tools.
  set(CPACK_DEBIAN_TOOLS_PACKAGE_BREAKS "ftd (<< 0.1.0-1)")
  set(CPACK_DEBIAN_TOOLS_PACKAGE_REPLACES "ftd (<< 0.1.0-1)")
  set(CPACK_DEBIAN_DEBUG_PACKAGE_SECTION "debug")
  set(CPACK_DEBIAN_DEBUG_PACKAGE_SHLIBDEPS OFF)
  set(CPACK_DEBIAN_DEBUG_PACKAGE_DEPENDS "ftd (= ${FTD_DEB_VERSION}) | ftd-tools (= ${FTD_DEB_VERSION})")
  set(CPACK_DEBIAN_DAEMON_PACKAGE_CONTROL_EXTRA
      "${_control}/postinst;${_control}/prerm;${_control}/postrm;${_control}/conffiles")
else()
  set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "${_daemon_description}")
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "libdlib-data, adduser")
  set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
      "${_control}/postinst;${_control}/prerm;${_control}/postrm;${_control}/conffiles")
endif()
if(CMAKE_CROSSCOMPILING)
  # CPack's dpkg-shlibdeps would read this machine's dpkg database and its amd64 libraries:
  # scripts/cross-arm64.sh works the Depends out against the arm64 sysroot and gives them to cpack.
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  endif()
endif()
include(CPack)
