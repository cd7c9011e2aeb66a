# Tests: pure kernel tests (GoogleTest) and MPI tests that run the same program at 1, 2, 3, 4 ranks.
find_package(GTest REQUIRED)

add_executable(kernel_tests kernel_test.cpp contact_kernel_test.cpp batched_forces_test.cpp material_test.cpp lattice_test.cpp
                            cell_patch_smoother_test.cpp)
target_link_libraries(kernel_tests PRIVATE mss_solvers GTest::gtest_main)
add_test(NAME kernels COMMAND kernel_tests)

# The element and batched kernels on every SIMD path of batched_forces.hpp: builds for baseline
# x86-64 (SSE2, the portable build), AVX2 and AVX-512, each run where the processor has the
# instructions (the kernels test above uses the build's own flags).
foreach(path baseline avx2 avx512)
  add_executable(simd_kernel_tests_${path} kernel_test.cpp batched_forces_test.cpp)
  target_link_libraries(simd_kernel_tests_${path} PRIVATE mss_model GTest::gtest_main)
  if(path STREQUAL "baseline")
    target_compile_options(simd_kernel_tests_${path} PRIVATE -march=x86-64 -mtune=generic)
    set(flag sse2)
  elseif(path STREQUAL "avx2")
    target_compile_options(simd_kernel_tests_${path} PRIVATE -march=x86-64 -mavx2 -mfma)
    set(flag avx2)
  else()
    target_compile_options(simd_kernel_tests_${path} PRIVATE -march=x86-64 -mavx512f -mavx512dq -mavx512vl -mavx2 -mfma
                           -Wno-uninitialized $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>) # GCC 12 warns inside its own intrinsics
    set(flag avx512f)
  endif()
  add_test(NAME simd.${path} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_if_cpu_supports.sh ${flag}
                                     $<TARGET_FILE:simd_kernel_tests_${path}>)
  set_tests_properties(simd.${path} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

set(MSS_MPIEXEC ${MPIEXEC_EXECUTABLE} --quiet --oversubscribe)
execute_process(COMMAND id -u OUTPUT_VARIABLE MSS_USER_ID OUTPUT_STRIP_TRAILING_WHITESPACE)
if(MSS_USER_ID STREQUAL "0")
  list(APPEND MSS_MPIEXEC --allow-run-as-root)
endif()
set(MSS_MPIEXEC ${MSS_MPIEXEC} PARENT_SCOPE)

# add_mpi_test(NAME program RANKS 1 2 4 [OUTPUT] ARGS ...): the same program at each rank count;
# OUTPUT gives each run its own -output_dir in the build tree.
function(add_mpi_test name program)
  cmake_parse_arguments(TEST "OUTPUT" "" "RANKS;ARGS" ${ARGN})
  foreach(ranks ${TEST_RANKS})
    set(output)
    if(TEST_OUTPUT)
      set(output -output_dir ${CMAKE_CURRENT_BINARY_DIR}/${name}-np${ranks})
    endif()
    add_test(NAME ${name}.np${ranks}
             COMMAND ${MSS_MPIEXEC} -n ${ranks} $<TARGET_FILE:${program}> ${TEST_ARGS} ${output})
    set_tests_properties(${name}.np${ranks} PROPERTIES PROCESSORS ${ranks})
  endforeach()
endfunction()

add_executable(parallel_force_test parallel_force_test.cpp)
target_link_libraries(parallel_force_test PRIVATE mss_simulation)
add_mpi_test(parallel_forces_box parallel_force_test RANKS 1 2 3 4 ARGS -shape box -cells 7,5,6)
add_mpi_test(parallel_forces_rows parallel_force_test RANKS 1 2 3 4 ARGS -shape box -cells 21,12,10 -row_batches)
add_mpi_test(parallel_forces_sphere parallel_force_test RANKS 1 2 3 4 ARGS -shape sphere -cells 9,9,9 -max_blocks 20)
add_mpi_test(parallel_forces_labels parallel_force_test RANKS 1 2 3 4 ARGS -shape box -cells 21,12,10 -labels -row_batches)

add_executable(topology_reuse_test topology_reuse_test.cpp)
target_link_libraries(topology_reuse_test PRIVATE mss_simulation)
add_mpi_test(topology_reuse topology_reuse_test RANKS 1 2 3 4)
add_executable(separation_in_place_test separation_in_place_test.cpp)
target_link_libraries(separation_in_place_test PRIVATE mss_simulation)
add_mpi_test(separation_in_place separation_in_place_test RANKS 1 2 3 4)
add_executable(removal_in_place_test removal_in_place_test.cpp)
target_link_libraries(removal_in_place_test PRIVATE mss_simulation)
add_mpi_test(removal_in_place removal_in_place_test RANKS 1 2 3 4)

add_executable(homogenization_test homogenization_test.cpp)
target_link_libraries(homogenization_test PRIVATE mss_simulation)
add_mpi_test(homogenization homogenization_test RANKS 1 2 4 OUTPUT)

add_executable(kick_and_drift_test kick_and_drift_test.cpp)
target_link_libraries(kick_and_drift_test PRIVATE mss_simulation GTest::gtest_main)
add_test(NAME kick_and_drift COMMAND kick_and_drift_test)

add_executable(integrator_test integrator_test.cpp)
target_link_libraries(integrator_test PRIVATE mss_simulation)
add_mpi_test(integrators integrator_test RANKS 1 2 4 OUTPUT)

# Checks that drive the mss program (Debian's python3 with numpy and h5py).
set(MSS_PYTHON /usr/bin/python3)
list(JOIN MSS_MPIEXEC " " MSS_MPIEXEC_STRING)
set(MSS_RUNS ${PROJECT_SOURCE_DIR}/runs)
set(MSS_CHECKS ${CMAKE_CURRENT_SOURCE_DIR}/run_checks.py)
add_test(NAME rank_independence.explicit_masked
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} rank-independence "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/rank-explicit ${MSS_RUNS}/organ.yaml)
add_test(NAME rank_independence.static
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} rank-independence "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/rank-static ${MSS_RUNS}/beam.yaml)
add_test(NAME rank_independence.alpha2
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} rank-independence "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/rank-alpha2 ${MSS_RUNS}/beam.yaml -problem dynamic -ts_type alpha2
                 -ts_dt 0.005 -ts_max_time 0.05 -damping_mass 10)
add_test(NAME rank_independence.implicit_volume
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} rank-independence "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/rank-implicit-volume ${PROJECT_SOURCE_DIR}/tests/scenes/checkpoint_block.yaml
                 -ts_type implicit_volume -checkpoint_interval 0)
add_test(NAME rank_independence.implicit_volume_masked
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} rank-independence "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/rank-implicit-volume-masked ${MSS_RUNS}/organ.yaml -ts_type implicit_volume)
# 61^3 particles: at 1 rank the Verlet pass writes the positions by streaming stores (from 4 MiB
# of them), at 2 and 4 ranks it does not.
add_test(NAME rank_independence.explicit_large
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} rank-independence "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/rank-explicit-large ${MSS_RUNS}/benchmarks/tissue_sample.yaml
                 -lattice_cells 60,60,60 -ts_type verlet -ts_max_steps 100)
add_test(NAME implicit_volume
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/implicit_volume_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> ${CMAKE_CURRENT_BINARY_DIR}/implicit-volume)
set_tests_properties(rank_independence.implicit_volume implicit_volume PROPERTIES PROCESSORS 2)
# Rigid tools: Hertz indentation (reduced), friction stick and slip, the live loop at 1 and 2
# ranks, restart and rank independence with friction, bad tool options.
add_test(NAME tool_contact
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tool_contact_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> ${CMAKE_CURRENT_BINARY_DIR}/tool-contact)
set_tests_properties(tool_contact PROPERTIES PROCESSORS 2 TIMEOUT 600)
# Topology changes: a bar cut through at 1, 2 and 4 ranks, restart mid-cut, resection under
# gravity, tearing from a notch, bad topology options.
add_test(NAME topology
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/topology_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> ${CMAKE_CURRENT_BINARY_DIR}/topology)
set_tests_properties(topology PROPERTIES PROCESSORS 2 TIMEOUT 600)
# A partial incision in a stretched sheet against the through-crack opening, at two resolutions.
add_test(NAME crack_opening
         COMMAND ${MSS_PYTHON} ${PROJECT_SOURCE_DIR}/runs/validation/crack_opening.py --check --mss $<TARGET_FILE:mss>
                 --mpiexec "${MSS_MPIEXEC_STRING} -n 2" --work ${CMAKE_CURRENT_BINARY_DIR}/crack-opening)
set_tests_properties(crack_opening PROPERTIES PROCESSORS 2 TIMEOUT 600)
# Label maps: CalculiX agreement (stored references), rank independence and restart with three
# labels, the cell multigrid, outputs, NIfTI axes/units/resampling, bad files, the anatomy scene.
add_test(NAME labels
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/label_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> ${CMAKE_CURRENT_BINARY_DIR}/labels)
set_tests_properties(labels PROPERTIES PROCESSORS 2 TIMEOUT 900)
add_test(NAME verlet_agreement.damped_gravity
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} verlet-agreement "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/verlet-damped ${PROJECT_SOURCE_DIR}/tests/scenes/checkpoint_block.yaml
                 -checkpoint_interval 0)
add_test(NAME verlet_agreement.plate
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} verlet-agreement "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/verlet-plate ${MSS_RUNS}/tension.yaml -problem dynamic -ts_max_time 0.01)
add_test(NAME newton_matrix.static
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} newton-matrix "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/newton-static ${MSS_RUNS}/compression.yaml)
add_test(NAME newton_matrix.alpha2
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} newton-matrix "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/newton-alpha2 ${MSS_RUNS}/compression.yaml -problem dynamic
                 -lattice_cells 8,8,8 -lattice_spacing 0.625 -ts_type alpha2 -ts_dt 0.01 -ts_max_time 0.05
                 -bc_z1_ramp 0.05)
add_test(NAME cell_multigrid
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} cell-multigrid "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/cell-multigrid ${MSS_RUNS}/compression.yaml)
set_tests_properties(cell_multigrid PROPERTIES PROCESSORS 2 TIMEOUT 600)
add_test(NAME damped_beam_settles
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} damped-settling "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/settling ${MSS_RUNS}/beam.yaml)
add_test(NAME mask_file
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} mask "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/mask ${MSS_RUNS}/tension.yaml)
find_program(PVPYTHON pvpython)
if(PVPYTHON)
  add_test(NAME paraview_frames
           COMMAND ${MSS_PYTHON} ${MSS_CHECKS} paraview-frames "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                   ${CMAKE_CURRENT_BINARY_DIR}/paraview ${MSS_RUNS}/organ.yaml)
  set_tests_properties(paraview_frames PROPERTIES PROCESSORS 2)
else()
  message(WARNING "pvpython not found (Debian package python3-paraview): the ParaView frames test is left out")
endif()
add_test(NAME checkpoint_restart
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} checkpoint "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/checkpoint ${CMAKE_CURRENT_SOURCE_DIR}/scenes/checkpoint_block.yaml)
set_tests_properties(checkpoint_restart PROPERTIES PROCESSORS 2 TIMEOUT 600)
find_program(SLURMCTLD slurmctld PATHS /usr/sbin)
if(SLURMCTLD)
  add_test(NAME slurm_cluster COMMAND bash ${PROJECT_SOURCE_DIR}/cluster/test_slurm.sh $<TARGET_FILE:mss>)
  set_tests_properties(slurm_cluster PROPERTIES PROCESSORS 2 TIMEOUT 600 RUN_SERIAL TRUE)
else()
  message(WARNING "slurmctld not found (Debian packages slurm-wlm, munge): the Slurm test is left out")
endif()
add_test(NAME stable_dt_estimate
         COMMAND ${MSS_PYTHON} ${PROJECT_SOURCE_DIR}/python/mss_tools/stable_step.py $<TARGET_FILE:mss> ""
                 --steps 1000 --iterations 8 --work ${CMAKE_CURRENT_BINARY_DIR}/stable-dt)
add_test(NAME stable_dt_estimate.implicit_volume
         COMMAND ${MSS_PYTHON} ${PROJECT_SOURCE_DIR}/python/mss_tools/stable_step.py $<TARGET_FILE:mss> ""
                 --steps 1000 --iterations 8 --ts_type implicit_volume
                 --work ${CMAKE_CURRENT_BINARY_DIR}/stable-dt-implicit-volume)
set_tests_properties(stable_dt_estimate stable_dt_estimate.implicit_volume PROPERTIES TIMEOUT 900)
# Reduced validation set against stored CalculiX results (tolerances in validation_check.py).
foreach(ranks 1 2 4)
  add_test(NAME validation.compression.np${ranks}
           COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation_check.py $<TARGET_FILE:mss>
                   "${MSS_MPIEXEC_STRING}" ${ranks} compression)
  add_test(NAME validation.beam.np${ranks}
           COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation_check.py $<TARGET_FILE:mss>
                   "${MSS_MPIEXEC_STRING}" ${ranks} beam)
  set_tests_properties(validation.compression.np${ranks} validation.beam.np${ranks} PROPERTIES PROCESSORS 2)
endforeach()
add_test(NAME bad_input
         COMMAND ${MSS_PYTHON} ${MSS_CHECKS} bad-input "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                 ${CMAKE_CURRENT_BINARY_DIR}/bad-input ${MSS_RUNS}/tension.yaml)
set_tests_properties(rank_independence.explicit_masked rank_independence.explicit_large rank_independence.static rank_independence.alpha2
                     damped_beam_settles mask_file bad_input PROPERTIES PROCESSORS 2)

# Every scene in runs/ at 2 ranks, with a physical quantity of its result checked (smoke_check.py).
file(GLOB MSS_SCENES ${MSS_RUNS}/*.yaml)
foreach(scene ${MSS_SCENES})
  get_filename_component(name ${scene} NAME_WE)
  add_test(NAME smoke.${name}
           COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/smoke_check.py "${MSS_MPIEXEC_STRING}" $<TARGET_FILE:mss>
                   ${CMAKE_CURRENT_BINARY_DIR}/smoke/${name} ${scene})
  set_tests_properties(smoke.${name} PROPERTIES PROCESSORS 2)
endforeach()

# The sources follow the project's .clang-format.
find_program(CLANG_FORMAT NAMES clang-format clang-format-14)
if(CLANG_FORMAT)
  file(GLOB_RECURSE MSS_SOURCES ${PROJECT_SOURCE_DIR}/src/*.[ch]pp ${PROJECT_SOURCE_DIR}/partition/*.[ch]pp
       ${PROJECT_SOURCE_DIR}/io/*.[ch]pp ${PROJECT_SOURCE_DIR}/tests/*.[ch]pp ${PROJECT_SOURCE_DIR}/runs/*.[ch]pp)
  add_test(NAME format COMMAND ${CLANG_FORMAT} --dry-run -Werror ${MSS_SOURCES})
endif()

# The layers link only downward: with the io layer's include roots (its own and those below), a
# header of the simulation layer is not found.
set(MSS_IO_ROOTS)
foreach(layer io partition lattice common model)
  list(APPEND MSS_IO_ROOTS -I${CMAKE_BINARY_DIR}/layers/${layer})
endforeach()
add_test(NAME layering.upward_include
         COMMAND ${CMAKE_CXX_COMPILER} -E ${MSS_IO_ROOTS} ${CMAKE_CURRENT_SOURCE_DIR}/layering/upward_include.cpp)
set_tests_properties(layering.upward_include PROPERTIES
                     PASS_REGULAR_EXPRESSION "simulation/force_model.hpp.*(No such file or directory|file not found)")

# Repeated runs bitwise at 1-4 ranks for every integrator and solver, restarts bitwise at 2-4 ranks.
add_test(NAME reproducibility
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reproducibility_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> ${CMAKE_CURRENT_BINARY_DIR}/reproducibility
                 ${CMAKE_CURRENT_SOURCE_DIR}/scenes/checkpoint_block.yaml ${MSS_RUNS}/beam.yaml)
set_tests_properties(reproducibility PROPERTIES PROCESSORS 2 TIMEOUT 1200)

# Hostile input, lost results and hangs (hostile_input_check.py).
add_test(NAME hostile_input
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/hostile_input_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> ${CMAKE_CURRENT_BINARY_DIR}/hostile-input
                 ${CMAKE_CURRENT_SOURCE_DIR}/scenes/checkpoint_block.yaml)
set_tests_properties(hostile_input PROPERTIES PROCESSORS 2 TIMEOUT 900)

# The default integrator's dynamic accuracy: the first bending frequency of a cantilever from its
# tip's free oscillation against the lattice's own eigenfrequency (dense solve), within 1 %.
add_executable(lattice_eigenfrequency lattice_eigenfrequency.cpp)
target_link_libraries(lattice_eigenfrequency PRIVATE mss_simulation)
add_test(NAME cantilever_frequency
         COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cantilever_frequency_check.py "${MSS_MPIEXEC_STRING}"
                 $<TARGET_FILE:mss> $<TARGET_FILE:lattice_eigenfrequency> ${CMAKE_CURRENT_BINARY_DIR}/cantilever-frequency)
set_tests_properties(cantilever_frequency PROPERTIES PROCESSORS 2)

# The run-time choice of the hot loop's instruction set (force_batches.hpp): every path the
# processor has gives the same run within round-off, and auto picks the best.
add_test(NAME simd_paths COMMAND ${MSS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/simd_paths_check.py $<TARGET_FILE:mss>
                                 ${CMAKE_CURRENT_BINARY_DIR}/simd-paths)
