# The log tools on recorded runs (integration): each fixture records one lockstep paper run with
# lcm-logger on a private LCM port; scripts/plot draws it and bldc-replay re-identifies it. The
# second runs the on-line estimator on a plant whose Rs ramps (+30 %) and whose J steps (+50 %,
# in the sine), for bldc-replay --online and the on-line figure.
set(BLDC_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
set(_log ${CMAKE_CURRENT_BINARY_DIR}/lockstep_run.lcmlog)
set(_types ${PROJECT_BINARY_DIR}/lcm_types/python)
file(GLOB _logger_bin ${PROJECT_SOURCE_DIR}/.venv/lib/python3*/site-packages/bin/lcm-logger)

add_test(NAME RecordedLockstepRun
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/record_lockstep_log.py
                 --plant $<TARGET_FILE:bldc-plant> --drive $<TARGET_FILE:bldc-drive>
                 --logger ${_logger_bin} --url "udpm://239.255.76.67:7693?ttl=0" --out ${_log} --types-dir ${_types})
set_tests_properties(RecordedLockstepRun PROPERTIES LABELS integration RUN_SERIAL TRUE
                     FIXTURES_SETUP bldc_recorded_run TIMEOUT 60)

add_test(NAME PlotDrawsEveryFigureOfARecordedRun
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py
                 --log ${_log} --types-dir ${_types} --workdir ${CMAKE_CURRENT_BINARY_DIR}/plot
                 Plot)
set_tests_properties(PlotDrawsEveryFigureOfARecordedRun PROPERTIES LABELS integration
                     FIXTURES_REQUIRED bldc_recorded_run TIMEOUT 60)

add_test(NAME ReplayGivesTheEstimatesTheLiveRunPublished
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/replay_test.py
                 --replay $<TARGET_FILE:bldc-replay> --log ${_log} --types-dir ${_types}
                 --workdir ${CMAKE_CURRENT_BINARY_DIR}/replay)
set_tests_properties(ReplayGivesTheEstimatesTheLiveRunPublished PROPERTIES LABELS integration
                     FIXTURES_REQUIRED bldc_recorded_run TIMEOUT 60)

set(_online_log ${CMAKE_CURRENT_BINARY_DIR}/online_lockstep_run.lcmlog)
add_test(NAME RecordedOnlineLockstepRun
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/record_lockstep_log.py
                 --plant $<TARGET_FILE:bldc-plant> --drive $<TARGET_FILE:bldc-drive>
                 --logger ${_logger_bin} --url "udpm://239.255.76.67:7694?ttl=0" --out ${_online_log}
                 --types-dir ${_types} --drive-arg=--online
                 --plant-arg=--schedule --plant-arg=Rs_Ohm:ramp:0.15:0.65:1.3
                 --plant-arg=--schedule --plant-arg=J_kgm2:step:0.8:1.5)
set_tests_properties(RecordedOnlineLockstepRun PROPERTIES LABELS integration RUN_SERIAL TRUE
                     FIXTURES_SETUP bldc_recorded_online_run TIMEOUT 60)

add_test(NAME ReplayOnlineGivesTheOnlineEstimatesTheLiveRunPublished
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/replay_online_test.py
                 --replay $<TARGET_FILE:bldc-replay> --log ${_online_log} --types-dir ${_types}
                 --workdir ${CMAKE_CURRENT_BINARY_DIR}/replay-online)
set_tests_properties(ReplayOnlineGivesTheOnlineEstimatesTheLiveRunPublished PROPERTIES
                     LABELS integration FIXTURES_REQUIRED bldc_recorded_online_run TIMEOUT 60)

add_test(NAME PlotDrawsTheOnlineFigureOfARecordedOnlineRun
         COMMAND ${BLDC_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py
                 --log ${_online_log} --types-dir ${_types}
                 --workdir ${CMAKE_CURRENT_BINARY_DIR}/plot-online PlotOnline)
set_tests_properties(PlotDrawsTheOnlineFigureOfARecordedOnlineRun PROPERTIES LABELS integration
                     FIXTURES_REQUIRED bldc_recorded_online_run TIMEOUT 60)

# The replays' own bookkeeping on synthetic samples (unit).
bldc_add_test(NAME replay_unit_test SOURCES replay_identification_test.cpp replay_online_test.cpp
              LIBS bldc::replay LABELS unit)
