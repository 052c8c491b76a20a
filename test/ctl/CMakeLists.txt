# bldc-ctl and the bldc Python module against real bldc-plant + bldc-drive processes, as a
# person uses them (integration). Each test has its own LCM port and socket folder.
set(_py ${PROJECT_SOURCE_DIR}/.venv/bin/python)
set(_dir ${CMAKE_CURRENT_SOURCE_DIR})

foreach(timing lockstep realtime)
  if(timing STREQUAL lockstep)
    set(_port 7721)
  else()
    set(_port 7722)
  endif()
  add_test(NAME CtlAnswersEveryCommandAndRefusal_${timing}
           COMMAND ${_py} ${_dir}/ctl_commands_test.py --build ${PROJECT_BINARY_DIR}
                   --url "udpm://239.255.76.67:${_port}?ttl=0" --timing ${timing})
  set_tests_properties(CtlAnswersEveryCommandAndRefusal_${timing} PROPERTIES
                       LABELS integration TIMEOUT 120)
endforeach()
