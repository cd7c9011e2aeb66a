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
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)

add_library(mss_core
  src/model/material.cpp
  src/lattice/lattice.cpp
  partition/block_partition.cpp
  partition/distributed_lattice.cpp
  src/common/errors.cpp
  src/simulation/force_model.cpp
  src/simulation/boundary_conditions.cpp
  src/simulation/stable_time_step.cpp
  src/simulation/simulation.cpp
  src/simulation/static_solver.cpp
  src/simulation/dynamic_solver.cpp
  src/simulation/verlet_ts.cpp
  src/simulation/first_order_implicit.cpp
  src/simulation/integrator_state.cpp
  src/simulation/linear_solver.cpp
  src/solvers/cell_patch_smoother.cpp
  src/solvers/line_patch_smoother.cpp
  src/solvers/cell_multigrid.cpp
  src/common/signals.cpp
  io/scene.cpp
  io/mask_file.cpp
  io/output_directory.cpp
  io/state_file.cpp
  io/summary.cpp
  io/frames.cpp
  io/checkpoint.cpp
)
target_include_directories(mss_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}
                                           ${METIS_INCLUDE_DIR})
target_link_libraries(mss_core PUBLIC MPI::MPI_CXX PkgConfig::PETSC PkgConfig::HDF5 Eigen3::Eigen ${METIS_LIBRARY})

add_executable(mss src/main.cpp)
target_link_libraries(mss PRIVATE mss_core)
# Force-evaluation micro-benchmark (runs/benchmarks/force_kernel.cpp); prints, asserts nothing.
add_executable(mss-force-benchmark runs/benchmarks/force_kernel.cpp)
target_link_libraries(mss-force-benchmark PRIVATE mss_core)
# Linear solvers at nu -> 1/2: why the iterations grow (runs/benchmarks/pressure_schur_study.cpp).
add_executable(mss-pressure-schur-study runs/benchmarks/pressure_schur_study.cpp)
target_link_libraries(mss-pressure-schur-study PRIVATE mss_core)
# How much two processes slow each other on this machine (no MPI): runs/benchmarks/machine_contention.sh.
add_executable(mss-contention-probe runs/benchmarks/contention_probe.cpp)

if(MSS_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
