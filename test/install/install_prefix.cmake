# cmake -DBUILD_DIR=... -DPREFIX=... -DBINDIR=... -DLIBDIR=... -DINCLUDEDIR=... -DDATADIR=...
#       -DDOCDIR=... -P install_prefix.cmake   (the folders: the build's GNUInstallDirs)
# Installs BUILD_DIR into a fresh PREFIX and checks that every file a user needs is there.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}")
endif()

set(expected
  ${BINDIR}/bldc-drive ${BINDIR}/bldc-plant
  ${BINDIR}/bldc-sim ${BINDIR}/bldc-replay
  ${LIBDIR}/bldc/liblcm.so.1
  ${LIBDIR}/libbldc_core.a
  ${LIBDIR}/cmake/bldc/bldcConfig.cmake
  ${LIBDIR}/cmake/bldc/bldcConfigVersion.cmake
  ${LIBDIR}/cmake/bldc/bldcTargets.cmake
  ${INCLUDEDIR}/bldc/core/control_core.hpp
  ${INCLUDEDIR}/bldc_lcm/drive_samples_t.hpp
  ${DATADIR}/java/bldc_lcm_types.jar
  ${DATADIR}/bldc/python/bldc_lcm/drive_samples_t.py
  ${DATADIR}/bldc/can/bldc_inverter.dbc
  ${DOCDIR}/inverter_protocol.md
  ${DATADIR}/bldc/scripts/can-up
  ${DATADIR}/bldc/scripts/lib/common.sh
  ${DATADIR}/bldc/systemd/bldc-drive.service
  ${DATADIR}/bldc/systemd/bldc-drive.default
  ${DATADIR}/bldc/sysusers/bldc-sysusers.conf
  ${DATADIR}/bldc/udev/60-bldc-cpu-dma-latency.rules)
set(missing "")
foreach(f IN LISTS expected)
  if(NOT EXISTS ${PREFIX}/${f})
    string(APPEND missing "  ${f}\n")
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "missing from ${PREFIX}:\n${missing}")
endif()

# The unit names the program of this prefix, not the configure step's default prefix.
file(READ ${PREFIX}/${DATADIR}/bldc/systemd/bldc-drive.service unit)
string(FIND "${unit}" "\nExecStart=${PREFIX}/${BINDIR}/bldc-drive " at)
if(at LESS 0)
  message(FATAL_ERROR "bldc-drive.service does not start ${PREFIX}/${BINDIR}/bldc-drive")
endif()
# can-up works from the prefix: --period-us alone only computes the bus load.
execute_process(COMMAND ${PREFIX}/${DATADIR}/bldc/scripts/can-up --period-us 250
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "%")
  message(FATAL_ERROR "the installed can-up --period-us 250 failed (${rc}):\n${out}")
endif()
list(LENGTH expected n)
message(STATUS "installed into ${PREFIX}: all ${n} expected files present")
