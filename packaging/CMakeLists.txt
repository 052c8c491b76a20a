# cmake --install build --prefix P: the programs, the files a user of them needs, the CMake
# package of the core library and the LCM types, and the example systemd unit. Layout
# (GNUInstallDirs; DATADIR = share):
#   bin/                      bldc-drive, bldc-plant, bldc-sim, bldc-replay, bldc-ctl
#   lib/bldc/liblcm.so.1      private copy of the LCM wheel's runtime, found through RUNPATH
#   lib/libbldc_core.a, include/bldc/core/, include/bldc_lcm/   (for find_package(bldc))
#   lib/cmake/bldc/           bldcConfig.cmake, bldcConfigVersion.cmake, bldcTargets*.cmake
#   share/java/bldc_lcm_types.jar       the Java LCM types (lcm-spy's class path)
#   share/bldc/python/bldc_lcm/         the Python LCM types
#   share/bldc/python/bldc/, lcm/       bldc-ctl's module (bldc.Drive) and the LCM wheel's module
#   share/bldc/can/bldc_inverter.dbc, share/doc/bldc_drive/inverter_protocol.md
#   share/bldc/config/*.toml            the example configurations, when config/ exists
#   share/bldc/scripts/can-up           (with lib/common.sh; the other scripts need the tree)
#   share/bldc/systemd/bldc-drive.service, share/bldc/udev/, share/bldc/sysusers/
set(BLDC_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/bldc)
set(BLDC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/bldc)
set(BLDC_INSTALL_PRIVATE_LIBDIR ${CMAKE_INSTALL_LIBDIR}/bldc)

# --- programs -------------------------------------------------------------------------------
# liblcm.so.1 comes from the project's .venv, which is neither on the loader's path nor a
# place a service should depend on: the prefix carries its own copy in a private folder (no
# clash with Debian's older liblcm.so.1), and the programs find it relative to themselves.
# SUNDIALS, glib, fmt are Debian's, in the loader's default path.
set(_bldc_programs bldc-drive bldc-plant bldc-sim bldc-replay)
file(RELATIVE_PATH _bldc_bin_to_private
  ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR} ${CMAKE_BINARY_DIR}/${BLDC_INSTALL_PRIVATE_LIBDIR})
set_target_properties(${_bldc_programs} PROPERTIES
  INSTALL_RPATH "$ORIGIN/${_bldc_bin_to_private}")
install(TARGETS ${_bldc_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES $<TARGET_FILE:lcm> DESTINATION ${BLDC_INSTALL_PRIVATE_LIBDIR}
        RENAME liblcm.so.1)  # the wheel's soname

# --- the CMake package: bldc::core, bldc::lcm_types, bldc::lcm_runtime -----------------------
set_target_properties(bldc_core PROPERTIES EXPORT_NAME core)
set_target_properties(bldc_lcm PROPERTIES EXPORT_NAME lcm_types)
set_target_properties(bldc_lcm_runtime PROPERTIES EXPORT_NAME lcm_runtime)
install(TARGETS bldc_core bldc_lcm bldc_lcm_runtime EXPORT bldcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/bldc/core
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bldc)
install(DIRECTORY ${PROJECT_BINARY_DIR}/lcm_types/include/bldc_lcm
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT bldcTargets NAMESPACE bldc:: DESTINATION ${BLDC_INSTALL_CMAKEDIR})

include(CMakePackageConfigHelpers)
configure_package_config_file(bldcConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/bldcConfig.cmake
  INSTALL_DESTINATION ${BLDC_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so only the same major.minor is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bldcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bldcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/bldcConfigVersion.cmake
        DESTINATION ${BLDC_INSTALL_CMAKEDIR})

# --- LCM types for Java and Python tools ------------------------------------------------------
install_jar(bldc_lcm_types_jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
install(DIRECTORY ${PROJECT_BINARY_DIR}/lcm_types/python/bldc_lcm
        DESTINATION ${BLDC_INSTALL_DATADIR}/python PATTERN __pycache__ EXCLUDE)

# --- bldc-ctl and the bldc Python module -------------------------------------------------------
# bin/bldc-ctl runs /usr/bin/env python3 on share/bldc/python: bldc (with the files derived from
# the C++ side), bldc_lcm, and the LCM wheel's own lcm module (its _lcm.so carries liblcm), so
# that the prefix needs no venv.
install(PROGRAMS ${BLDC_PYTHON_DIR}/install/bldc-ctl DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${BLDC_PYTHON_DIR}/bldc
        DESTINATION ${BLDC_INSTALL_DATADIR}/python PATTERN __pycache__ EXCLUDE)
get_filename_component(_bldc_lcm_site ${lcm_DIR}/../../.. ABSOLUTE)
install(DIRECTORY ${_bldc_lcm_site}/lcm
        DESTINATION ${BLDC_INSTALL_DATADIR}/python PATTERN __pycache__ EXCLUDE)

# --- files for the bench ----------------------------------------------------------------------
install(FILES ${PROJECT_SOURCE_DIR}/drivers/can/bldc_inverter.dbc
        DESTINATION ${BLDC_INSTALL_DATADIR}/can)
install(FILES ${PROJECT_SOURCE_DIR}/docs/inverter_protocol.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
# Every config/*.toml present at install time (none before config/ exists).
if(EXISTS ${PROJECT_SOURCE_DIR}/config)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${BLDC_INSTALL_DATADIR}/config
          FILES_MATCHING PATTERN "*.toml")
endif()
# scripts/can-up needs only ip, candump and lib/common.sh's logging: it works from the prefix.
# The others (setup, test, hil, spy, plot, replay, bench, vmrun) build and run the source tree
# with its .venv and stay there.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/can-up
        DESTINATION ${BLDC_INSTALL_DATADIR}/scripts)
install(FILES ${PROJECT_SOURCE_DIR}/scripts/lib/common.sh
        DESTINATION ${BLDC_INSTALL_DATADIR}/scripts/lib)

# --- the service ------------------------------------------------------------------------------
# The unit names bldc-drive by absolute path, so it is written at install time, for the prefix
# given to cmake --install (not the one of the configure step).
install(CODE "
  set(BLDC_DRIVE_PROGRAM \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/bldc-drive\")
  set(BLDC_DOC_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/bldc-drive.service.in\"
                 \"${CMAKE_CURRENT_BINARY_DIR}/systemd/bldc-drive.service\" @ONLY)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/systemd/bldc-drive.service
              ${CMAKE_CURRENT_SOURCE_DIR}/systemd/bldc-drive.default
        DESTINATION ${BLDC_INSTALL_DATADIR}/systemd)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/systemd/bldc-sysusers.conf
        DESTINATION ${BLDC_INSTALL_DATADIR}/sysusers)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/udev/60-bldc-cpu-dma-latency.rules
        DESTINATION ${BLDC_INSTALL_DATADIR}/udev)
