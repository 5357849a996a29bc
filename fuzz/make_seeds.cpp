// Writes the binary seeds of the fuzz targets from the formats' own encoders, so
// the seeds follow the code: snapshots/, transition_log/ (a log file, and one
// record's payload with the target's framing byte), transition_sample/ (CDR).
//   make_fuzz_seeds OUT_DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/nn/parameter_snapshot.h"
#include "cbtrl/transport/transport.h"

namespace {

namespace fs = std::filesystem;

void write(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::uint8_t> readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// n transitions of an environment of `obs` observations and `actions` actions.
cbtrl::rl::TransitionBatch batch(int n, int obs, int actions) {
  cbtrl::rl::TransitionBatch b;
  b.observations = obs;
  b.mask_words = (actions + 63) / 64;
  for (int i = 0; i < n; ++i) {
    b.env.push_back(static_cast<std::uint32_t>(i % 2));
    b.episode.push_back(static_cast<std::uint64_t>(i / 2));
    b.node.push_back(1 + i % 2);
    for (int k = 0; k < obs; ++k) {
      b.obs.push_back(0.1f * static_cast<float>(k + i));
      b.next_obs.push_back(0.1f * static_cast<float>(k + i + 1));
    }
    b.action.push_back(i % actions);
    b.reward.push_back(-0.5f * static_cast<float>(i));
    b.flags.push_back(static_cast<std::uint8_t>(i == n - 1 ? cbtrl::rl::kTerminated : 0));
    for (int w = 0; w < b.mask_words; ++w) {
      const int left = actions - 64 * w;
      const std::uint64_t all = left >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << left) - 1;
      b.mask.push_back(i % 3 == 2 ? all & 0x5555555555555555ULL : all);
      b.next_mask.push_back(all);
    }
    b.log_prob.push_back(-1.0f);
    b.value.push_back(0.25f);
    b.conditions.push_back(static_cast<std::uint64_t>(i % 4));
    b.next_conditions.push_back(static_cast<std::uint64_t>((i + 1) % 4));
    b.policy_version.push_back(3);
    b.estimator_version.push_back(2);
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out);

  cbtrl::nn::ParameterSnapshot s{7, "mlp 4-8t-25i", std::vector<float>(4 * 8 + 8 + 8 * 25 + 25, 0.125f)};
  write(out / "snapshot" / "mlp.snap", cbtrl::nn::encodeSnapshot(s));
  write(out / "snapshot" / "empty.snap", cbtrl::nn::encodeSnapshot({0, "", {}}));

  const fs::path log = out / "scratch.log";
  fs::remove(log);
  {
    cbtrl::feasibility::TransitionLog writer(log, [](cbtrl::feasibility::LoggedBatch&&) {});
    writer.append({"actor-0", 0, 1, batch(5, 4, 25)});
    writer.append({"actor-1", 3, 0, batch(2, 37, 6250)});
  }
  std::vector<std::uint8_t> file = readAll(log);
  fs::remove(log);
  std::vector<std::uint8_t> raw = {1};  // the target's first byte: odd, a whole file
  raw.insert(raw.end(), file.begin(), file.end());
  write(out / "transition_log" / "file.bin", raw);
  // The first record's payload, for the framed mode (first byte even): the file's
  // 12-byte header and the record's 12-byte length and CRC stripped.
  {
    cbtrl::feasibility::TransitionLog one(log, [](cbtrl::feasibility::LoggedBatch&&) {});
    one.append({"actor-0", 0, 1, batch(5, 4, 25)});
  }
  file = readAll(log);
  fs::remove(log);
  std::vector<std::uint8_t> framed = {0};
  framed.insert(framed.end(), file.begin() + 24, file.end());
  write(out / "transition_log" / "payload.bin", framed);

  write(out / "transition_sample" / "goal_reach.cdr", cbtrl::transport::encodeTransitionSample(batch(6, 4, 25), "actor-0", 9, 1));
  write(out / "transition_sample" / "warehouse.cdr",
        cbtrl::transport::encodeTransitionSample(batch(2, 37, 6250), "actor-1", 0, 3));
  std::printf("fuzz seeds in %s\n", out.c_str());
  return 0;
}
