# The bldc Python package (bldc.Drive, bldc-ctl) under <build>/python: the sources copied, plus
# what is derived from the C++ side so that Python restates none of it:
#   bldc/_channels.py         the channel suffixes and the default drive name, read from
#                             include/bldc/server/lcm_channels.hpp (its kSuffix... lines),
#   bldc/drive_defaults.toml  bldc-drive --print-config (the default LCM URL, identification
#                             time, ...), regenerated whenever bldc-drive is rebuilt.
# The LCM message classes are bldc_lcm (lcm_types/, <build>/lcm_types/python).
# <build>/python/bldc-ctl runs the console with the project's .venv; the installed bin/bldc-ctl
# runs /usr/bin/env python3 with share/bldc/python (bldc, bldc_lcm and the wheel's lcm module).
set(BLDC_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} CACHE INTERNAL "")
set(_pkg ${CMAKE_CURRENT_BINARY_DIR}/bldc)
set(_sources __init__.py drive.py ctl.py watch.py)
set(_copied)
foreach(f IN LISTS _sources)
  add_custom_command(OUTPUT ${_pkg}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/bldc/${f} ${_pkg}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bldc/${f} VERBATIM)
  list(APPEND _copied ${_pkg}/${f})
endforeach()

set(_header ${PROJECT_SOURCE_DIR}/include/bldc/server/lcm_channels.hpp)
add_custom_command(OUTPUT ${_pkg}/_channels.py ${_pkg}/drive_defaults.toml
  COMMAND ${CMAKE_COMMAND} -DHEADER=${_header} -DDRIVE=$<TARGET_FILE:bldc-drive> -DOUT_DIR=${_pkg}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/generate.cmake
  DEPENDS ${_header} bldc-drive ${CMAKE_CURRENT_SOURCE_DIR}/generate.cmake
  COMMENT "Deriving bldc/_channels.py and bldc/drive_defaults.toml" VERBATIM)

# The build tree's launcher: the .venv's Python, the build's packages.
set(BLDC_CTL_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
set(BLDC_CTL_PATH_CODE
    "[\"${CMAKE_CURRENT_BINARY_DIR}\", \"${PROJECT_BINARY_DIR}/lcm_types/python\"]")
configure_file(bldc-ctl.in ${CMAKE_CURRENT_BINARY_DIR}/bldc-ctl @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                WORLD_READ WORLD_EXECUTE)
# The installed launcher: share/bldc/python relative to bin/.
file(RELATIVE_PATH _bin_to_python
  /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_DATADIR}/bldc/python)
set(BLDC_CTL_PYTHON "/usr/bin/env python3")
set(BLDC_CTL_PATH_CODE
    "[os.path.join(os.path.dirname(os.path.realpath(__file__)), \"${_bin_to_python}\")]")
configure_file(bldc-ctl.in ${CMAKE_CURRENT_BINARY_DIR}/install/bldc-ctl @ONLY)

add_custom_target(bldc_python ALL DEPENDS ${_copied} ${_pkg}/_channels.py
                                          ${_pkg}/drive_defaults.toml bldc_lcm_python)
