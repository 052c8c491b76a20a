# cmake -DPREFIX=... -DLCM_PREFIX=... -DSOURCE=... -DBINARY=... -DGENERATOR=...
#       [-DCXX_FLAGS=...] [-DEXE_LINKER_FLAGS=...] -P build_consumer.cmake
# Configures, builds and runs the consumer project against the installed PREFIX only: the
# package registry is off, so nothing can come from this project's build tree.
file(REMOVE_RECURSE ${BINARY})
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run("configure the consumer" ${CMAKE_COMMAND} -S ${SOURCE} -B ${BINARY} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${PREFIX}\;${LCM_PREFIX}"
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}"
    "-DCMAKE_EXE_LINKER_FLAGS=${EXE_LINKER_FLAGS}")
string(FIND "${out}" " from ${PREFIX}/" at)
if(at LESS 0)
  message(FATAL_ERROR "find_package(bldc) did not find the package in ${PREFIX}:\n${out}")
endif()
run("build the consumer" ${CMAKE_COMMAND} --build ${BINARY})
run("run the consumer" ${BINARY}/bldc_consumer)
message(STATUS "consumer output:\n${out}")
foreach(line "ok: phase profiles" "ok: electrical identifier within 1 %" "ok: LCM round trip")
  string(FIND "${out}" "${line}" at)
  if(at LESS 0)
    message(FATAL_ERROR "the consumer did not print '${line}'")
  endif()
endforeach()
