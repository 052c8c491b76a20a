# cmake --install into a temporary prefix (fixture), then what a user of the prefix does: build
# a consumer with find_package(bldc), run the installed programs, verify the systemd unit.
# All integration: they need the whole build (cmake --install installs what is built).
get_filename_component(_lcm_prefix ${lcm_DIR}/../../.. ABSOLUTE)  # the wheel's site-packages
set(_work ${CMAKE_CURRENT_BINARY_DIR}/work)
set(_prefix ${_work}/prefix)

add_test(NAME InstallPutsEveryFileIntoAPrefix
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${_prefix}
                 -DBINDIR=${CMAKE_INSTALL_BINDIR} -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
                 -DINCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR} -DDATADIR=${CMAKE_INSTALL_DATADIR}
                 -DDOCDIR=${CMAKE_INSTALL_DOCDIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_prefix.cmake)
set_tests_properties(InstallPutsEveryFileIntoAPrefix PROPERTIES LABELS integration
                     FIXTURES_SETUP bldc_installed TIMEOUT 60)

# The consumer gets this build's compiler flags: the installed static libraries of a sanitizer
# build (scripts/sanitize) reference the sanitizer runtimes, which only -fsanitize=... links.
add_test(NAME AConsumerBuildsAgainstTheInstalledPackageWithFindPackage
         COMMAND ${CMAKE_COMMAND} -DPREFIX=${_prefix} -DLCM_PREFIX=${_lcm_prefix}
                 -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DBINARY=${_work}/consumer
                 -DGENERATOR=${CMAKE_GENERATOR} "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
                 "-DEXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/build_consumer.cmake)
set_tests_properties(AConsumerBuildsAgainstTheInstalledPackageWithFindPackage PROPERTIES
                     LABELS integration FIXTURES_REQUIRED bldc_installed TIMEOUT 90)

# The installed programs load the prefix's own liblcm (RUNPATH), not the build's .venv;
# bldc-ctl runs the system's python3 on the prefix's share/bldc/python.
add_test(NAME InstalledProgramsRunFromThePrefix
         COMMAND env -u LD_LIBRARY_PATH bash -c
                 "set -e; for p in bldc-drive bldc-plant bldc-sim bldc-replay bldc-ctl; do \"$0/$p\" --help >/dev/null; echo \"$p --help: ok\"; done"
                 ${_prefix}/${CMAKE_INSTALL_BINDIR})
set_tests_properties(InstalledProgramsRunFromThePrefix PROPERTIES LABELS integration
                     FIXTURES_REQUIRED bldc_installed)

add_test(NAME InstalledSystemdUnitVerifies
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh
                 ${_prefix}/${CMAKE_INSTALL_DATADIR}/bldc/systemd/bldc-drive.service
                 ${_prefix}/${CMAKE_INSTALL_BINDIR}/bldc-drive)
set_tests_properties(InstalledSystemdUnitVerifies PROPERTIES LABELS integration
                     FIXTURES_REQUIRED bldc_installed SKIP_RETURN_CODE 77 TIMEOUT 30)
