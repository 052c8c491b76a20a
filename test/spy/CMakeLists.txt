# lcm-spy with the project's types jar (scripts/spy), tested on a real run: LcmLogTypesCheck finds
# each logged channel's type by fingerprint as lcm-spy does and decodes every message, and a
# screenshot of lcm-spy under Xvfb (saved in this build folder) shows the channels.
include(UseJava)  # its variables are per directory (Java was found in lcm_types/)
add_jar(lcm_log_types_check SOURCES LcmLogTypesCheck.java
        INCLUDE_JARS lcm-java bldc_lcm_types_jar)

get_target_property(_lcm_jar lcm-java JAR_FILE)
get_filename_component(_lcm_java_dir ${_lcm_jar} DIRECTORY)
get_target_property(_types_jar bldc_lcm_types_jar JAR_FILE)
get_target_property(_check_jar lcm_log_types_check JAR_FILE)
# lcm-spy's own class path (its launcher in the wheel) plus the types and the check, so that
# LCMTypeDatabase scans exactly what it scans in lcm-spy.
set(_spy_classpath
  ${_lcm_jar} ${_lcm_java_dir}/jchart2d-3.2.2.jar ${_lcm_java_dir}/xmlgraphics-commons-1.3.1.jar
  ${_lcm_java_dir}/jide-oss-2.9.7.jar ${_types_jar} ${_check_jar})
string(REPLACE ";" ":" _spy_classpath "${_spy_classpath}")
set(BLDC_SPY_CHECK_CLASSPATH ${_spy_classpath} PARENT_SCOPE)  # test/ctl: the two-drive log

# Every channel bldc-drive and bldc-plant publish in a --run paper experiment, and the command
# channels (the test sends ARM commands during the recorded run).
set(_channels BLDC_DRIVE_SAMPLES BLDC_DRIVE_STATE BLDC_DRIVE_STATUS BLDC_IDENTIFIED_PARAMS
              BLDC_LOOP_STATS BLDC_LINK_STATS BLDC_PLANT_TRUTH BLDC_PLANT_PARAMS
              BLDC_DRIVE_COMMAND BLDC_DRIVE_COMMAND_REPLY)
list(TRANSFORM _channels PREPEND "--require;")

add_test(NAME LcmSpyDecodesEveryChannel
         COMMAND ${PROJECT_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/spy_test.py
                 --spy ${PROJECT_SOURCE_DIR}/scripts/spy --jar ${_types_jar}
                 --check-classpath ${_spy_classpath}
                 --plant $<TARGET_FILE:bldc-plant> --drive $<TARGET_FILE:bldc-drive>
                 --logger $<TARGET_FILE_DIR:lcm-gen>/lcm-logger
                 --lcm-url "udpm://239.255.76.67:7695?ttl=0"
                 --outdir ${CMAKE_CURRENT_BINARY_DIR}
                 --types-dir ${PROJECT_BINARY_DIR}/lcm_types/python
                 ${_channels})
set_tests_properties(LcmSpyDecodesEveryChannel PROPERTIES LABELS integration
                     SKIP_RETURN_CODE 77 TIMEOUT 90)

# Without a display scripts/spy says how to get one instead of lcm-spy's Java stack trace.
add_test(NAME SpyScriptExplainsAMissingDisplay
         COMMAND env -u DISPLAY ${PROJECT_SOURCE_DIR}/scripts/spy --no-setup)
set_tests_properties(SpyScriptExplainsAMissingDisplay PROPERTIES LABELS unit
                     PASS_REGULAR_EXPRESSION "no X display.*xvfb-run -a scripts/spy")
