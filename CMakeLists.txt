cmake_minimum_required(VERSION 3.25)
project(cbtrl VERSION 0.1.0 LANGUAGES CXX)

# Learning behaviour-tree controllers with progress constraints.
# Module map (arrows point one way): core <- btxml, envs <- actors, learner,
# feasibility <- apps. Only transport/ (later) sees Fast DDS.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CBTRL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CBTRL_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(CBTRL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CBTRL_WERROR "Treat warnings as errors (CI: scripts/test.sh); off by default, so that a newer compiler's new warnings do not stop a user's build" OFF)
set(CBTRL_FUZZ_ENGINE "replay" CACHE STRING
    "Fuzz targets: replay (a driver the test suite runs over seeds and mutations) or libfuzzer (Clang; scripts/fuzz.sh)")
set(CBTRL_ARCH "auto" CACHE STRING
    "Target ISA for -march: auto (the best x86-64 level this build host runs), portable (compiler default), or a -march value such as x86-64-v3")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CbtrlOptions)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tinyxml2 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(btxml)
add_subdirectory(envs)
add_subdirectory(actors)
add_subdirectory(learner)
add_subdirectory(feasibility)
option(CBTRL_BUILD_TRANSPORT "Build the Fast DDS transport (idl/, transport/)" ON)
if(CBTRL_BUILD_TRANSPORT)
  add_subdirectory(idl)
  add_subdirectory(transport)
endif()
add_subdirectory(report)
add_subdirectory(training)
add_subdirectory(view)
if(CBTRL_BUILD_TRANSPORT)
  add_subdirectory(distributed)
endif()
add_subdirectory(apps)

if(CBTRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CBTRL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CBTRL_BUILD_TRANSPORT)
  add_subdirectory(fuzz)  # after enable_testing(): its short runs are tests
endif()

# A sanitized build's executables carry the sanitizer options the suite needs
# (cmake/sanitizer_defaults.cpp), every one of them, those added later included.
if(CBTRL_SANITIZE)
  function(cbtrl_sanitizer_defaults dir)
    get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    foreach(t IN LISTS targets)
      get_target_property(type ${t} TYPE)
      if(type STREQUAL "EXECUTABLE")
        target_sources(${t} PRIVATE ${PROJECT_SOURCE_DIR}/cmake/sanitizer_defaults.cpp)
      endif()
    endforeach()
    get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    foreach(d IN LISTS subdirs)
      cbtrl_sanitizer_defaults(${d})
    endforeach()
  endfunction()
  cbtrl_sanitizer_defaults(${PROJECT_SOURCE_DIR})
endif()
