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

# Two named pairs on one URL, recorded by lcm-logger: no message crosses over, and lcm-spy's type
# lookup decodes every channel of both.
add_test(NAME TwoDrivesOnOneLcmUrlNeverHearEachOther
         COMMAND ${_py} ${_dir}/two_drives_test.py --build ${PROJECT_BINARY_DIR}
                 --url "udpm://239.255.76.67:7723?ttl=0"
                 --logger $<TARGET_FILE_DIR:lcm-gen>/lcm-logger
                 --spy-check-classpath ${BLDC_SPY_CHECK_CLASSPATH})
set_tests_properties(TwoDrivesOnOneLcmUrlNeverHearEachOther PROPERTIES
                     LABELS integration TIMEOUT 120 DEPENDS LcmSpyDecodesEveryChannel)

# bldc-ctl watch in tmux: the screen captured and checked, Ctrl-C, and the 100 Hz rate kept.
add_test(NAME CtlWatchShowsTheDriveLiveInATerminal
         COMMAND ${_py} ${_dir}/watch_tmux_test.py --build ${PROJECT_BINARY_DIR}
                 --url "udpm://239.255.76.67:7724?ttl=0")
set_tests_properties(CtlWatchShowsTheDriveLiveInATerminal PROPERTIES
                     LABELS integration TIMEOUT 120)

# Every script and program refuses bad arguments with exit 2 and one line, before starting
# anything.
add_test(NAME ScriptsRefuseBadArgumentsBeforeStartingAnything
         COMMAND ${_py} ${_dir}/front_door_test.py --root ${PROJECT_SOURCE_DIR}
                 --build ${PROJECT_BINARY_DIR})
set_tests_properties(ScriptsRefuseBadArgumentsBeforeStartingAnything PROPERTIES
                     LABELS integration TIMEOUT 120)

# The installed unit under systemd as PID 1 (scripts/vmrun --systemd): user, real-time grants,
# the console against it; its output is the README's "Running the drive as a service".
add_test(NAME DriveServiceRunsUnderSystemdInVm
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/vmrun --systemd --
                 ${_dir}/service_in_vm.sh ${PROJECT_BINARY_DIR})
set_tests_properties(DriveServiceRunsUnderSystemdInVm PROPERTIES LABELS "integration;vm"
                     RESOURCE_LOCK qemu_vm SKIP_RETURN_CODE 77 TIMEOUT 600
                     ENVIRONMENT "BLDC_VM_TIMEOUT=540;BLDC_VM_SMP=2;BLDC_VM_MEM=1G")
