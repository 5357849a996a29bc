# Fuzz targets for every reader of untrusted bytes (docs/reliability.md,
# "Fuzzing"). With CBTRL_FUZZ_ENGINE=libfuzzer (Clang; scripts/fuzz.sh) they are
# libFuzzer binaries for long runs. Otherwise each links replay_driver.cpp, and
# the suite runs it over its seed corpus and CBTRL_FUZZ_MUTATIONS seeded
# mutations of it (Fuzz.* in ctest; under the sanitizer build, the short form).
set(CBTRL_FUZZ_MUTATIONS 3000 CACHE STRING "Mutations each fuzz target runs in the test suite")

add_executable(make_fuzz_seeds make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE cbtrl::feasibility cbtrl::transport cbtrl::options)

set(cbtrl_fuzz_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
set(cbtrl_fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

# cbtrl_add_fuzzer(NAME DEPS... SEEDS...): SEEDS are files or directories.
function(cbtrl_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS;SEEDS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} cbtrl::options)
  if(CBTRL_FUZZ_ENGINE STREQUAL "libfuzzer")
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${name} PRIVATE replay_driver.cpp)
    if(CBTRL_BUILD_TESTS)
      add_test(NAME Fuzz.${name} COMMAND ${name} --mutations ${CBTRL_FUZZ_MUTATIONS} ${ARG_SEEDS})
      set_tests_properties(Fuzz.${name} PROPERTIES FIXTURES_REQUIRED cbtrl_fuzz_seeds)
    endif()
  endif()
endfunction()

cbtrl_add_fuzzer(fuzz_tree_xml DEPS cbtrl::btxml
                 SEEDS ${PROJECT_SOURCE_DIR}/trees ${cbtrl_fuzz_corpus}/tree_xml)
cbtrl_add_fuzzer(fuzz_expression DEPS cbtrl::bt SEEDS ${cbtrl_fuzz_corpus}/expression)
cbtrl_add_fuzzer(fuzz_train_config DEPS cbtrl::training
                 SEEDS ${PROJECT_SOURCE_DIR}/configs ${PROJECT_SOURCE_DIR}/tests/data)
cbtrl_add_fuzzer(fuzz_snapshot DEPS cbtrl::nn SEEDS ${cbtrl_fuzz_seeds}/snapshot)
cbtrl_add_fuzzer(fuzz_transition_log DEPS cbtrl::feasibility SEEDS ${cbtrl_fuzz_seeds}/transition_log)
cbtrl_add_fuzzer(fuzz_transition_sample DEPS cbtrl::transport SEEDS ${cbtrl_fuzz_seeds}/transition_sample)

if(CBTRL_BUILD_TESTS AND NOT CBTRL_FUZZ_ENGINE STREQUAL "libfuzzer")
  add_test(NAME Fuzz.seeds COMMAND make_fuzz_seeds ${cbtrl_fuzz_seeds})
  set_tests_properties(Fuzz.seeds PROPERTIES FIXTURES_SETUP cbtrl_fuzz_seeds)
endif()
add_custom_target(fuzz_seeds COMMAND make_fuzz_seeds ${cbtrl_fuzz_seeds} DEPENDS make_fuzz_seeds)
