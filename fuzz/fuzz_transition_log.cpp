// The transition log reader (a run's dataset, a prior dataset) on arbitrary
// files. The first byte picks the framing: odd, the rest is the file as it is
// (magic, version, records); even, the rest is one record's payload, framed with
// a valid header, length and CRC-32, so that the fuzzer reaches the decoder
// behind the checksum (a CRC is no defence against a crafted file). Every
// record it accepts goes through TransitionBatch::problem, as in the trainer.
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/nn/parameter_snapshot.h"
#include "fuzz_target.h"

namespace {

const std::filesystem::path& scratchFile() {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("cbtrl-fuzz-log-" + std::to_string(::getpid()) + ".log");
  return path;
}

std::vector<std::uint8_t> framedRecord(const std::uint8_t* payload, std::size_t n, std::uint8_t version) {
  std::vector<std::uint8_t> file = {'C', 'B', 'T', 'R', 'L', 'T', 'L', '1'};
  const std::uint32_t v = version;  // 1 or 2
  const auto* vp = reinterpret_cast<const std::uint8_t*>(&v);
  file.insert(file.end(), vp, vp + 4);
  const std::uint64_t length = n;
  const std::uint32_t crc = cbtrl::nn::crc32(std::span(payload, n));
  const auto* lp = reinterpret_cast<const std::uint8_t*>(&length);
  const auto* cp = reinterpret_cast<const std::uint8_t*>(&crc);
  file.insert(file.end(), lp, lp + 8);
  file.insert(file.end(), cp, cp + 4);
  file.insert(file.end(), payload, payload + n);
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0];
  std::vector<std::uint8_t> file =
      (mode & 1) ? std::vector<std::uint8_t>(data + 1, data + size) : framedRecord(data + 1, size - 1, (mode & 2) ? 1 : 2);
  const std::filesystem::path& path = scratchFile();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
  }
  try {
    cbtrl::feasibility::readTransitionLog(path, [](cbtrl::feasibility::LoggedBatch&& r) {
      // What the trainer does with a record before it trusts it, at both tasks' sizes.
      (void)r.batch.problem(4, 25, 2);
      (void)r.batch.problem(37, 6250, 5);
    });
  } catch (const cbtrl::feasibility::TransitionLogError& e) {
    cbtrl::fuzz::requireNamed(e, path.string());
  }
  return 0;
}
