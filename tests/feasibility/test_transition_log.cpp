// The feasibility trainer's on-disk dataset: what is appended is read back
// unchanged after a restart; a crash mid-append loses only the torn record;
// corruption is an error naming the file and offset, and the file is not touched.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "cbtrl/feasibility/transition_log.h"
#include "cbtrl/nn/parameter_snapshot.h"

using namespace cbtrl;
namespace fs = std::filesystem;

namespace {

feasibility::LoggedBatch makeRecord(std::uint64_t seq, int n) {
  feasibility::LoggedBatch r;
  r.actor = "actor-" + std::to_string(seq % 3);
  r.sequence = seq;
  r.stage = static_cast<std::uint32_t>(seq % 2);
  rl::TransitionBatch& b = r.batch;
  b.observations = 4;
  b.mask_words = 1;
  for (int i = 0; i < n; ++i) {
    b.env.push_back(static_cast<std::uint32_t>(i));
    b.episode.push_back(seq * 10 + static_cast<std::uint64_t>(i));
    b.node.push_back(i % 3);
    for (int d = 0; d < 4; ++d) {
      b.obs.push_back(0.5f * static_cast<float>(i * 4 + d) + static_cast<float>(seq));
      b.next_obs.push_back(-0.25f * static_cast<float>(i + d));
    }
    b.action.push_back(i % 25);
    b.reward.push_back(-0.01f * static_cast<float>(i));
    b.flags.push_back(static_cast<std::uint8_t>(i % 8));
    b.mask.push_back(0x1ffffffULL ^ (seq + static_cast<std::uint64_t>(i)));
    b.log_prob.push_back(-1.25f);
    b.value.push_back(0.75f);
    b.conditions.push_back(static_cast<std::uint64_t>(i % 4));
    b.next_conditions.push_back(static_cast<std::uint64_t>((i + 1) % 4));
    b.policy_version.push_back(seq);
    b.estimator_version.push_back(seq + 1);
  }
  return r;
}

void expectSame(const feasibility::LoggedBatch& a, const feasibility::LoggedBatch& b) {
  EXPECT_EQ(a.actor, b.actor);
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.stage, b.stage);
  EXPECT_EQ(a.batch.observations, b.batch.observations);
  EXPECT_EQ(a.batch.obs, b.batch.obs);
  EXPECT_EQ(a.batch.next_obs, b.batch.next_obs);
  EXPECT_EQ(a.batch.mask, b.batch.mask);
  EXPECT_TRUE(b.batch.next_mask.empty());
  EXPECT_EQ(a.batch.flags, b.batch.flags);
  EXPECT_EQ(a.batch.conditions, b.batch.conditions);
  EXPECT_EQ(a.batch.estimator_version, b.batch.estimator_version);
}

class TransitionLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cbtrl-log-test-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::vector<feasibility::LoggedBatch> readBack(const fs::path& path, std::uint64_t* dropped = nullptr) {
  std::vector<feasibility::LoggedBatch> got;
  feasibility::TransitionLog log(path, [&](feasibility::LoggedBatch&& r) { got.push_back(std::move(r)); });
  if (dropped) *dropped = log.droppedTailBytes();
  return got;
}

}  // namespace

TEST_F(TransitionLogTest, WhatIsAppendedIsReadBackAfterARestartAndAppendingContinues) {
  const fs::path path = dir_ / "transitions.log";
  {
    feasibility::TransitionLog log(path, [](feasibility::LoggedBatch&&) { FAIL() << "a new log has no records"; });
    for (std::uint64_t s = 0; s < 5; ++s) log.append(makeRecord(s, 40));
    log.sync();
    EXPECT_EQ(log.records(), 5);
  }
  {
    std::vector<feasibility::LoggedBatch> got;
    feasibility::TransitionLog log(path, [&](feasibility::LoggedBatch&& r) { got.push_back(std::move(r)); });
    ASSERT_EQ(got.size(), 5u);
    for (std::uint64_t s = 0; s < 5; ++s) expectSame(makeRecord(s, 40), got[s]);
    log.append(makeRecord(5, 7));
  }
  const auto all = readBack(path);
  ASSERT_EQ(all.size(), 6u);
  expectSame(makeRecord(5, 7), all[5]);
}

TEST_F(TransitionLogTest, ATornLastRecordIsDroppedAndTheRestKept) {
  const fs::path path = dir_ / "transitions.log";
  std::uintmax_t whole = 0;
  {
    feasibility::TransitionLog log(path, {});
    log.append(makeRecord(0, 30));
    log.append(makeRecord(1, 30));
    whole = log.bytes();
    log.append(makeRecord(2, 30));
  }
  fs::resize_file(path, whole + 100);  // a crash in the middle of the third append
  std::uint64_t dropped = 0;
  const auto got = readBack(path, &dropped);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(dropped, 100u);
  EXPECT_EQ(fs::file_size(path), whole) << "the torn record is cut off, so that appends continue after record 1";
  fs::resize_file(path, whole + 5);  // a torn record header
  EXPECT_EQ(readBack(path).size(), 2u);
}

TEST_F(TransitionLogTest, AReadOnlyReadOfAnotherRunsLogChangesNothing) {
  // A prior dataset (another run's log) is read, never repaired: its torn tail is
  // skipped and reported, and the file keeps every byte.
  const fs::path path = dir_ / "transitions.log";
  std::uintmax_t whole = 0;
  {
    feasibility::TransitionLog log(path, {});
    log.append(makeRecord(0, 20));
    log.append(makeRecord(1, 20));
    whole = log.bytes();
    log.append(makeRecord(2, 20));
  }
  fs::resize_file(path, whole + 40);  // the writer crashed inside the third append
  std::vector<feasibility::LoggedBatch> got;
  long records = 0;
  const std::uint64_t torn = feasibility::readTransitionLog(
      path, [&](feasibility::LoggedBatch&& r) { got.push_back(std::move(r)); }, &records);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(records, 2);
  EXPECT_EQ(torn, 40u);
  expectSame(makeRecord(1, 20), got[1]);
  EXPECT_EQ(fs::file_size(path), whole + 40) << "read-only";
  EXPECT_THROW(feasibility::readTransitionLog(dir_ / "missing.log", {}), feasibility::TransitionLogError);
}

TEST_F(TransitionLogTest, CorruptionIsAnErrorNamingTheFileAndOffsetAndTheFileIsUntouched) {
  const fs::path path = dir_ / "transitions.log";
  {
    feasibility::TransitionLog log(path, {});
    log.append(makeRecord(0, 30));
    log.append(makeRecord(1, 30));
  }
  const auto size = fs::file_size(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size - 10));
    f.put('\x7f');
  }
  try {
    readBack(path);
    FAIL() << "a flipped byte must be detected";
  } catch (const feasibility::TransitionLogError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find("record 1 at offset"), std::string::npos) << what;
    EXPECT_NE(what.find("CRC"), std::string::npos) << what;
  }
  EXPECT_EQ(fs::file_size(path), size);
}

TEST_F(TransitionLogTest, AnotherFileOrAnotherFormatVersionIsRefused) {
  const fs::path other = dir_ / "other.log";
  { std::ofstream(other) << "hello, this is not a log"; }
  EXPECT_THROW(readBack(other), feasibility::TransitionLogError);
  const fs::path future = dir_ / "future.log";
  {
    std::ofstream f(future, std::ios::binary);
    f.write("CBTRLTL1", 8);
    const std::uint32_t version = 9;
    f.write(reinterpret_cast<const char*>(&version), 4);
  }
  try {
    readBack(future);
    FAIL();
  } catch (const feasibility::TransitionLogError& e) {
    EXPECT_NE(std::string(e.what()).find("format version 9"), std::string::npos) << e.what();
  }
}

TEST_F(TransitionLogTest, ALogNamesWhatItsTransitionsAreAndAnotherRunsDataIsRefusedBeforeAnyIsRead) {
  const fs::path path = dir_ / "transitions.log";
  const feasibility::DatasetIdentity warehouse{"warehouse", 37, 6250, "00000000000000aa"};
  {
    feasibility::TransitionLog log(path, {}, warehouse);
    log.append(makeRecord(0, 10));
  }
  const auto size = fs::file_size(path);
  feasibility::DatasetIdentity found;
  long records = 0;
  feasibility::readTransitionLog(path, {}, &records, warehouse, &found);
  EXPECT_EQ(found, warehouse);
  EXPECT_EQ(records, 1);
  // Reopened for appending without an identity, the log keeps its own.
  EXPECT_EQ(feasibility::TransitionLog(path, {}).identity(), warehouse);

  // The same sizes under another observation transform, or another environment:
  // refused by the reader and by a log opened to append, nothing replayed or written.
  feasibility::DatasetIdentity rescaled = warehouse;
  rescaled.observation_transform = "00000000000000bb";
  const feasibility::DatasetIdentity other{"goal_reach_2d", 4, 25, "0000000000000001"};
  for (const auto& [expected, says] :
       {std::pair{rescaled, "observation_transform is 00000000000000aa, not 00000000000000bb"},
        std::pair{other, "environment is warehouse, not goal_reach_2d; observations is 37, not 4"}}) {
    try {
      feasibility::readTransitionLog(
          path, [](feasibility::LoggedBatch&&) { FAIL() << "nothing is read"; }, nullptr, expected);
      FAIL() << says;
    } catch (const feasibility::TransitionLogError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string() + ": not this run's data: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
    EXPECT_THROW(feasibility::TransitionLog(
                     path, [](feasibility::LoggedBatch&&) { FAIL(); }, expected),
                 feasibility::TransitionLogError);
  }
  EXPECT_EQ(fs::file_size(path), size);
  EXPECT_EQ(readBack(path).size(), 1u);
}

TEST_F(TransitionLogTest, RepeatedMasksAreStoredOnceABatchAndReadBackRowByRow) {
  // 512 transitions over 6250 actions (98 words a mask): all allowed but two rows.
  feasibility::LoggedBatch r = makeRecord(7, 512);
  rl::TransitionBatch& b = r.batch;
  const int words = 98;
  b.mask_words = words;
  b.mask.assign(512 * words, ~std::uint64_t{0});
  b.next_mask = b.mask;
  b.mask[3 * words + 5] = 0x1234;
  b.next_mask[200 * words] = 0;
  const fs::path path = dir_ / "t.log";
  {
    feasibility::TransitionLog log(path, {});
    log.append(r);
  }
  const auto got = readBack(path);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].batch.mask, b.mask);
  EXPECT_EQ(got[0].batch.next_mask, b.next_mask);
  // Two masks of 512 rows are 2 x 401 KB raw; stored as 2 distinct rows each plus an index a row.
  EXPECT_LT(fs::file_size(path), 512u * (2 * 4 * 4 + 200));
}

// A record with a valid length and CRC (a CRC is no defence against a crafted
// file) whose few bytes of mask index would expand into gigabytes of masks: refused
// before anything is allocated, naming the file.
TEST_F(TransitionLogTest, AMaskTableThatWouldExpandPastItsBoundIsRefusedBeforeItIsAllocated) {
  std::vector<std::uint8_t> payload;
  auto put = [&](auto v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    payload.insert(payload.end(), p, p + sizeof(v));
  };
  put(std::uint64_t{1});
  payload.push_back('a');                             // actor "a"
  put(std::uint64_t{0});                              // sequence
  put(std::uint32_t{0});                              // stage
  put(std::int32_t{4});                               // observations
  put(std::int32_t{1 << 26});                         // mask words: 2^26 a row
  for (int i = 0; i < 8; ++i) put(std::uint64_t{0});  // env ... flags: empty
  put(std::uint64_t{4} << 26);                        // 2^28 mask words in all (2 GiB) ...
  put(std::uint64_t{0});                              // ... from no distinct row
  put(std::uint64_t{4});                              // and 4 index entries
  for (int i = 0; i < 4; ++i) put(std::uint32_t{0});
  std::vector<std::uint8_t> file = {'C', 'B', 'T', 'R', 'L', 'T', 'L', '1', 2, 0, 0, 0};
  const std::uint64_t length = payload.size();
  const std::uint32_t crc = nn::crc32(payload);
  for (int i = 0; i < 8; ++i) file.push_back(static_cast<std::uint8_t>(length >> (8 * i)));
  for (int i = 0; i < 4; ++i) file.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
  file.insert(file.end(), payload.begin(), payload.end());
  const fs::path path = dir_ / "crafted.log";
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
  try {
    feasibility::readTransitionLog(path, [](feasibility::LoggedBatch&&) { FAIL() << "nothing is replayed"; });
    FAIL() << "the crafted record was accepted";
  } catch (const feasibility::TransitionLogError& e) {
    EXPECT_NE(std::string(e.what()).find("expands past 1 GiB"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("crafted.log"), std::string::npos) << e.what();
  }
}
