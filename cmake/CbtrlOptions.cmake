# Project-wide compile options, applied through an interface target so that
# third-party code is not compiled with our warnings.
add_library(cbtrl_options INTERFACE)
add_library(cbtrl::options ALIAS cbtrl_options)
# What changes the ABI of our headers (-march sets Eigen's alignment, and so do
# the sanitizers: a program built without them that destroyed an Mlp made in a
# library built with them freed it with the wrong allocator, "double free or
# corruption"). Every library passes it on to whatever links it; cbtrl::options
# carries it too.
add_library(cbtrl_abi INTERFACE)
add_library(cbtrl::abi ALIAS cbtrl_abi)
target_link_libraries(cbtrl_options INTERFACE cbtrl_abi)
target_compile_options(cbtrl_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
if(CBTRL_WERROR)
  target_compile_options(cbtrl_options INTERFACE -Werror)
endif()
# No implicit fused multiply-adds in our scalar code: gcc's default (fast) lets
# inlining decisions change rounding, so an unrelated edit changed a seeded RL
# run's numbers. Eigen's kernels use explicit FMA instructions either way.
target_compile_options(cbtrl_options INTERFACE -ffp-contract=off)
# The ISA matters (docs/performance.md: the 6250-action forward+backward runs 2.4x
# faster with AVX2+FMA than with the SSE2 default, the masked softmax 3.5x).
# "auto" picks the best x86-64 micro-architecture level of the build host, so a
# binary may not run on an older host: container builds set CBTRL_ARCH explicitly.
set(cbtrl_march "")
if(CBTRL_ARCH STREQUAL "auto")
  if(EXISTS /proc/cpuinfo AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    file(READ /proc/cpuinfo cbtrl_cpuinfo LIMIT 16384)
    if(cbtrl_cpuinfo MATCHES " avx512f" AND cbtrl_cpuinfo MATCHES " avx512bw" AND cbtrl_cpuinfo MATCHES " avx512vl"
       AND cbtrl_cpuinfo MATCHES " avx512dq" AND cbtrl_cpuinfo MATCHES " avx512cd")
      set(cbtrl_march x86-64-v4)
    elseif(cbtrl_cpuinfo MATCHES " avx2" AND cbtrl_cpuinfo MATCHES " fma" AND cbtrl_cpuinfo MATCHES " bmi2")
      set(cbtrl_march x86-64-v3)
    endif()
  endif()
elseif(NOT CBTRL_ARCH STREQUAL "portable" AND NOT CBTRL_ARCH STREQUAL "")
  set(cbtrl_march ${CBTRL_ARCH})
endif()
if(cbtrl_march)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=${cbtrl_march} cbtrl_march_supported)
  if(cbtrl_march_supported)
    target_compile_options(cbtrl_abi INTERFACE -march=${cbtrl_march})
    if(cbtrl_march MATCHES "v4|native" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # gcc 12 reports '__Y may be used uninitialized' inside its own avx512fintrin.h
      # wherever Eigen's AVX-512 kernels are inlined: a false positive in a system
      # header that cannot be silenced per header once inlined.
      target_compile_options(cbtrl_options INTERFACE -Wno-maybe-uninitialized)
    endif()
    message(STATUS "cbtrl: -march=${cbtrl_march} (CBTRL_ARCH=${CBTRL_ARCH})")
  else()
    message(WARNING "cbtrl: the compiler does not take -march=${cbtrl_march}; building for its default ISA")
  endif()
endif()
if(CBTRL_SANITIZE)
  # Through cbtrl_abi: Eigen trusts malloc's alignment only without
  # __SANITIZE_ADDRESS__, so an instrumented library and an uninstrumented
  # program free each other's matrices differently (Abi.* under ASan, measured).
  target_compile_options(cbtrl_abi INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(cbtrl_abi INTERFACE -fsanitize=address,undefined)  # the runtime, for whatever links an instrumented library
  # Eigen's matrix-product kernels, instrumented, ran 20-45x slower than in Release
  # (ASan and UBSan check every load of the packed panels): the goal-reach launch
  # tests' learner and feasibility trainer took most of the suite's time. Under the
  # sanitizers the products go to OpenBLAS instead, uninstrumented; scripts/test.sh
  # runs it on one thread (OPENBLAS_NUM_THREADS=1, deterministic). The pthreads
  # build, not the serial one: the serial build is not safe to call from two
  # threads at once (an estimator ensemble's members train in parallel), and
  # FeasibilityEstimator.ALoadedEstimatorTrainsAgainstTheLoadedValues... failed
  # with it on two cores and passed pinned to one. For every target in the tree,
  # not through cbtrl_options: a product compiled two ways in one program is an
  # ODR violation (an Eigen matrix freed by the other allocation path was one, measured).
  find_library(CBTRL_OPENBLAS_THREADSAFE openblas PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread NO_DEFAULT_PATH)
  if(NOT CBTRL_OPENBLAS_THREADSAFE)
    message(FATAL_ERROR "cbtrl: CBTRL_SANITIZE needs OpenBLAS's pthreads build (libopenblas-pthread-dev; scripts/install-deps.sh)")
  endif()
  add_compile_definitions(EIGEN_USE_BLAS)
  link_libraries(${CBTRL_OPENBLAS_THREADSAFE})
  message(STATUS "cbtrl: sanitized build, matrix products in ${CBTRL_OPENBLAS_THREADSAFE}")
endif()
if(CBTRL_FUZZ_ENGINE STREQUAL "libfuzzer")
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CBTRL_FUZZ_ENGINE=libfuzzer needs Clang (CXX=clang++; scripts/fuzz.sh)")
  endif()
  # Coverage for libFuzzer in every library of ours; the targets link the engine.
  target_compile_options(cbtrl_options INTERFACE -fsanitize=fuzzer-no-link)
elseif(NOT CBTRL_FUZZ_ENGINE STREQUAL "replay")
  message(FATAL_ERROR "CBTRL_FUZZ_ENGINE is '${CBTRL_FUZZ_ENGINE}': replay or libfuzzer")
endif()

# cbtrl_add_library(NAME SOURCES... DEPS...): one module = one target with a
# public include/ directory and private sources.
function(cbtrl_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} cbtrl::abi PRIVATE cbtrl::options ${ARG_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
