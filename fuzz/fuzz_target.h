#pragma once
// What every fuzz target shares. A target feeds one input to a reader of
// untrusted bytes and lets through only the errors that reader documents, with
// a message that names the input; any other exception, a crash, a sanitizer
// report or a hang is a finding. Built either as a libFuzzer binary
// (CBTRL_FUZZ_ENGINE=libfuzzer, Clang) or with replay_driver.cpp, which runs
// the seed corpus and seeded mutations of it (the suite's short form).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace cbtrl::fuzz {

/// A documented error must say where: abort (a finding) unless `what` names `where`.
inline void requireNamed(const std::exception& e, std::string_view where) {
  if (std::string_view(e.what()).find(where) == std::string_view::npos) {
    std::fprintf(stderr, "fuzz: an error that does not name '%.*s': %s\n", static_cast<int>(where.size()), where.data(),
                 e.what());
    std::abort();
  }
}

/// A property of a successful read that does not hold.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::abort();
}

}  // namespace cbtrl::fuzz
