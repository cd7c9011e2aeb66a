# Tests: pure kernel tests (GoogleTest) and MPI tests that run the same program at 1, 2, 3, 4 ranks.
find_package(GTest REQUIRED)

add_executable(kernel_tests kernel_test.cpp material_test.cpp lattice_test.cpp)
target_link_libraries(kernel_tests PRIVATE mss_core GTest::gtest_main)
add_test(NAME kernels COMMAND kernel_tests)

set(MSS_MPIEXEC ${MPIEXEC_EXECUTABLE} --oversubscribe)
execute_process(COMMAND id -u OUTPUT_VARIABLE MSS_USER_ID OUTPUT_STRIP_TRAILING_WHITESPACE)
if(MSS_USER_ID STREQUAL "0")
  list(APPEND MSS_MPIEXEC --allow-run-as-root)
endif()
set(MSS_MPIEXEC ${MSS_MPIEXEC} PARENT_SCOPE)

# add_mpi_test(NAME program RANKS 1 2 4 ARGS ...)
function(add_mpi_test name program)
  cmake_parse_arguments(TEST "" "" "RANKS;ARGS" ${ARGN})
  foreach(ranks ${TEST_RANKS})
    add_test(NAME ${name}.np${ranks} COMMAND ${MSS_MPIEXEC} -n ${ranks} $<TARGET_FILE:${program}> ${TEST_ARGS})
    set_tests_properties(${name}.np${ranks} PROPERTIES PROCESSORS ${ranks})
  endforeach()
endfunction()

add_executable(parallel_force_test parallel_force_test.cpp)
target_link_libraries(parallel_force_test PRIVATE mss_core)
add_mpi_test(parallel_forces_box parallel_force_test RANKS 1 2 3 4 ARGS -shape box -cells 7,5,6)
add_mpi_test(parallel_forces_sphere parallel_force_test RANKS 1 2 3 4 ARGS -shape sphere -cells 9,9,9 -max_blocks 20)

add_executable(homogenization_test homogenization_test.cpp)
target_link_libraries(homogenization_test PRIVATE mss_core)
foreach(ranks 1 2 4)
  add_test(NAME homogenization.np${ranks}
           COMMAND ${MSS_MPIEXEC} -n ${ranks} $<TARGET_FILE:homogenization_test>
                   -output_dir ${CMAKE_CURRENT_BINARY_DIR}/homogenization-np${ranks})
  set_tests_properties(homogenization.np${ranks} PROPERTIES PROCESSORS ${ranks})
endforeach()

add_executable(integrator_test integrator_test.cpp)
target_link_libraries(integrator_test PRIVATE mss_core)
foreach(ranks 1 2 4)
  add_test(NAME integrators.np${ranks}
           COMMAND ${MSS_MPIEXEC} -n ${ranks} $<TARGET_FILE:integrator_test>
                   -output_dir ${CMAKE_CURRENT_BINARY_DIR}/integrators-np${ranks})
  set_tests_properties(integrators.np${ranks} PROPERTIES PROCESSORS ${ranks})
endforeach()
