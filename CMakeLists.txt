cmake_minimum_required(VERSION 3.18)
project(mss VERSION 0.1.0 LANGUAGES CXX C)

# Hybrid 3D cubic mass-spring model on METIS-partitioned lattices, integrated with PETSc.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(MSS_NATIVE "Compile with -O3 -march=native" OFF)
option(MSS_TESTS "Build the tests" ON)
option(MSS_BENCHMARKS "Build the research and benchmark programs of runs/benchmarks" OFF)
if(MSS_NATIVE)
  add_compile_options(-O3 -march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter -fopenmp-simd -fno-math-errno)

find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(HDF5_PREFER_PARALLEL TRUE)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-openmpi)
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
# Debian libnifti2-dev: NIfTI-1 and NIfTI-2 label images (its CMake package names files outside the
# multiarch directory, so the library is found directly)
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)

# The layers, each a library that links only the layers below it:
#   model (Eigen only), common (PETSc helpers) -> lattice -> partition -> io -> solvers, contact -> simulation -> mss
# A layer sees the headers of its own folder and of the layers it links, nothing else: each
# folder is reached through an include root of its own (build/layers/NAME/FOLDER -> the
# sources), so that an include of a higher layer's header does not compile.
function(mss_layer name folder)
  cmake_parse_arguments(LAYER "" "" "SOURCES;LINKS" ${ARGN})
  get_filename_component(leaf ${folder} NAME)
  set(root ${CMAKE_BINARY_DIR}/layers/${name})
  file(MAKE_DIRECTORY ${root})
  if(NOT EXISTS ${root}/${leaf})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${folder} ${root}/${leaf} SYMBOLIC)
  endif()
  list(TRANSFORM LAYER_SOURCES PREPEND ${folder}/)
  add_library(mss_${name} ${LAYER_SOURCES})
  target_include_directories(mss_${name} PUBLIC ${root})
  target_link_libraries(mss_${name} PUBLIC ${LAYER_LINKS})
endfunction()

mss_layer(model src/model SOURCES material.cpp LINKS Eigen3::Eigen)
mss_layer(common src/common SOURCES errors.cpp signals.cpp options.cpp problem_kinds.cpp
          LINKS Eigen3::Eigen MPI::MPI_CXX PkgConfig::PETSC)
mss_layer(lattice src/lattice SOURCES lattice.cpp topology.cpp faces.cpp components.cpp LINKS mss_model mss_common)
mss_layer(partition partition SOURCES block_partition.cpp distributed_lattice.cpp spare_slots.cpp removal_in_place.cpp assembly_rounds.cpp LINKS mss_lattice ${METIS_LIBRARY})
target_include_directories(mss_partition PRIVATE ${METIS_INCLUDE_DIR})
mss_layer(io io SOURCES scene.cpp scene_file.cpp mask_file.cpp output_directory.cpp state_file.cpp summary.cpp frames.cpp
          history_file.cpp checkpoint.cpp tool_options.cpp topology_options.cpp label_image.cpp label_options.cpp
          LINKS mss_partition PkgConfig::HDF5 PkgConfig::YAML)
target_include_directories(mss_io PRIVATE ${NIFTI_INCLUDE_DIR})
target_link_libraries(mss_io PRIVATE ${NIFTI_LIBRARY} ${ZNZ_LIBRARY} z m)
mss_layer(solvers src/solvers SOURCES direct_solver.cpp cell_patch_smoother.cpp line_patch_smoother.cpp
          cell_multigrid.cpp LINKS mss_io)
mss_layer(contact src/contact SOURCES tool_contact.cpp live_input.cpp LINKS mss_io)
# The explicit hot loop once per x86-64 instruction set, chosen at run time (force_batches.hpp),
# and the Verlet pass for baseline and AVX-512 (formulations/kick_and_drift.hpp: the same roundings
# on both, no multiply-add contraction).
set(MSS_SIMD_SOURCES)
set_source_files_properties(src/simulation/force_batches_baseline.cpp PROPERTIES COMPILE_OPTIONS
                            "-march=x86-64;-mtune=generic")
set_source_files_properties(src/simulation/formulations/kick_and_drift_baseline.cpp PROPERTIES COMPILE_OPTIONS
                            "-ffp-contract=off")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set(MSS_SIMD_SOURCES force_batches_avx2.cpp force_batches_avx512.cpp force_batches_avx512_zen.cpp
                       formulations/kick_and_drift_avx512.cpp)
  set_source_files_properties(src/simulation/force_batches.cpp src/simulation/formulations/kick_and_drift.cpp
                              PROPERTIES COMPILE_DEFINITIONS MSS_SIMD_DISPATCH)
  set_source_files_properties(src/simulation/force_batches_avx2.cpp PROPERTIES COMPILE_OPTIONS
                              "-march=x86-64;-mavx2;-mfma")
  # With GCC, -fschedule-insns -fsched-pressure: instructions scheduled before register allocation,
  # which interleaves the independent spring chains of a batch (GCC does not by default on x86;
  # Clang, the README's build, schedules so by default and knows neither flag).
  set(MSS_AVX512_OPTIONS -march=x86-64 -mavx512f -mavx512dq -mavx512vl -mavx2 -mfma)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    list(APPEND MSS_AVX512_OPTIONS -fschedule-insns -fsched-pressure)
  endif()
  set_source_files_properties(src/simulation/force_batches_avx512.cpp PROPERTIES COMPILE_OPTIONS "${MSS_AVX512_OPTIONS}")
  set_source_files_properties(src/simulation/formulations/kick_and_drift_avx512.cpp PROPERTIES COMPILE_OPTIONS
                              "${MSS_AVX512_OPTIONS};-ffp-contract=off")
  # the same scheduled for AMD Zen (taken on AMD processors: force_batches.cpp)
  set_source_files_properties(src/simulation/force_batches_avx512_zen.cpp PROPERTIES COMPILE_OPTIONS
                              "${MSS_AVX512_OPTIONS};-mtune=znver3")
else()
  set_source_files_properties(src/simulation/force_batches_baseline.cpp PROPERTIES COMPILE_OPTIONS "")
endif()
mss_layer(simulation src/simulation
          SOURCES force_model.cpp force_model_separation.cpp force_model_removal.cpp force_model_stiffness.cpp force_model_measures.cpp cell_visitor.hpp
                  boundary_conditions.cpp mechanical_system.cpp stable_time_step.cpp volume_pressure.cpp integrator_choice.cpp
                  force_batches.cpp force_batch_layout.cpp force_batches_baseline.cpp ${MSS_SIMD_SOURCES}
                  linear_solver.cpp option_help.cpp simulation.cpp static_solver.cpp dynamic_solver.cpp run_monitors.cpp topology_events.cpp topology_change.cpp topology_in_place.cpp
                  formulation.cpp formulation_in_place.cpp formulations/verlet_ts.cpp formulations/verlet.cpp formulations/kick_and_drift.cpp formulations/kick_and_drift_baseline.cpp formulations/split_verlet.cpp
                  formulations/first_order_explicit.cpp formulations/generalized_alpha.cpp
                  formulations/first_order_implicit.cpp formulations/integrator_state.cpp
                  formulations/implicit_volume.cpp
          LINKS mss_solvers mss_contact)

add_executable(mss src/main.cpp)
target_link_libraries(mss PRIVATE mss_simulation)

if(MSS_BENCHMARKS)
  # The machine's peak multiply-add rate and memory bandwidth (the explicit step's limit analysis).
  add_executable(mss-machine-peak runs/benchmarks/machine_peak.cpp)
  # Force-evaluation micro-benchmark; prints, asserts nothing.
  add_executable(mss-force-benchmark runs/benchmarks/force_kernel.cpp)
  target_link_libraries(mss-force-benchmark PRIVATE mss_simulation)
  # Linear solvers at nu -> 1/2: why the iterations grow (a research program).
  add_executable(mss-pressure-schur-study runs/benchmarks/pressure_schur_study.cpp)
  target_link_libraries(mss-pressure-schur-study PRIVATE mss_simulation)
  # How much two processes slow each other on this machine (no MPI): runs/benchmarks/machine_contention.sh.
  add_executable(mss-contention-probe runs/benchmarks/contention_probe.cpp)
endif()

if(MSS_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
