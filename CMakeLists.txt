cmake_minimum_required(VERSION 3.18)
project(rockcd_solver LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
option(ROCKCD_SANITIZE "Build the solver with AddressSanitizer and UBSan" OFF)

# Eigen: the cmeel-eigen build requirement puts Eigen3Config.cmake on the
# build environment's site-packages prefix (scikit-build-core adds it to
# CMAKE_PREFIX_PATH); a system libeigen3-dev works as well.
find_package(Python COMPONENTS Interpreter)
if(Python_Interpreter_FOUND)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c "import os,sys;print(';'.join(os.path.join(p,'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p,'cmeel.prefix'))))"
    OUTPUT_VARIABLE ROCKCD_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND CMAKE_PREFIX_PATH "${ROCKCD_CMEEL_PREFIX}")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(rockcd_solver SHARED solver_ext/src/solver.cpp solver_ext/src/prepare.cpp solver_ext/src/step_solve.cpp
  solver_ext/src/integrate.cpp solver_ext/src/collide.cpp solver_ext/src/local_nsgs.cpp)
target_include_directories(rockcd_solver PRIVATE solver_ext/include solver_ext/src)
target_link_libraries(rockcd_solver PRIVATE Eigen3::Eigen)
set_target_properties(rockcd_solver PROPERTIES CXX_VISIBILITY_PRESET hidden PREFIX "lib")
target_compile_definitions(rockcd_solver PRIVATE ROCKCD_BUILDING_DLL EIGEN_NO_DEBUG)
# no fused multiply-add contraction, so that the instructions a compiler picks
# do not change the results (tests/test_solver_methods.py holds a golden hash)
target_compile_options(rockcd_solver PRIVATE -ffp-contract=off)
# SSE3 on x86-64 (every x86-64 processor since 2005 has it): its movddup
# makes the NSGS sweep's two-lane broadcasts one instruction (+7 % updates/s
# measured, docs/benchmarks.md); the arithmetic is the same to the bit (the
# golden hash). Nothing newer: -march=native would let Eigen use FMA
# instructions, which change the results.
option(ROCKCD_SSE3 "Build the solver with -msse3 on x86-64" ON)
include(CheckCXXCompilerFlag)
if(ROCKCD_SSE3 AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  check_cxx_compiler_flag(-msse3 ROCKCD_HAVE_MSSE3)
  if(ROCKCD_HAVE_MSSE3)
    target_compile_options(rockcd_solver PRIVATE -msse3)
  endif()
endif()
# OpenMP for the banded sweep's threads (settings.order RCD_ORDER_BANDED,
# rcd_world_set_threads); without it the library runs every sweep on one
# thread and rcd_max_threads() says 1. No result depends on the thread count.
option(ROCKCD_OPENMP "Build the solver's banded sweep with OpenMP threads" ON)
if(ROCKCD_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    target_link_libraries(rockcd_solver PRIVATE OpenMP::OpenMP_CXX)
    target_compile_definitions(rockcd_solver PRIVATE ROCKCD_OPENMP)
  endif()
endif()
if(ROCKCD_SANITIZE)
  target_compile_options(rockcd_solver PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -O1 -g)
  target_link_options(rockcd_solver PRIVATE -fsanitize=address,undefined)
else()
  target_compile_options(rockcd_solver PRIVATE -O3 -Wall -Wextra)
endif()

if(SKBUILD)
  install(TARGETS rockcd_solver LIBRARY DESTINATION rockcd/solver_ext RUNTIME DESTINATION rockcd/solver_ext)
  install(FILES package/__init__.py package/__main__.py DESTINATION rockcd)
else()
  install(TARGETS rockcd_solver LIBRARY DESTINATION ${CMAKE_INSTALL_PREFIX})
endif()
