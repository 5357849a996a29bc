// Real Fast DDS on this host (shared memory + UDP on 127.0.0.1), no mocks. Each
// test uses a domain id derived from its pid and a partition named by its pid and
// name, so that tests ctest runs at once never see each other even when their
// domains coincide.
#include <gtest/gtest.h>
#include <unistd.h>

#include <map>
#include <optional>
#include <set>
#include <thread>

#include "cbtrl/transport/transport.h"

using namespace cbtrl;
using namespace std::chrono_literals;

namespace {

// Domain ids must stay <= 232 (port arithmetic); tests add 0, 50, 100 or 150.
int testDomain() { return 10 + static_cast<int>(::getpid() % 50); }

transport::TransportOptions testOptions(int domain_offset) {
  transport::TransportOptions o;
  o.domain_id = testDomain() + domain_offset;
  o.partition =
      "cbtrl-test:" + std::to_string(::getpid()) + ":" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  return o;
}

rl::TransitionBatch makeBatch(int n, std::uint64_t tag) {
  rl::TransitionBatch b;
  b.observations = 4;
  b.mask_words = 1;
  for (int i = 0; i < n; ++i) {
    b.env.push_back(static_cast<std::uint32_t>(i % 8));
    b.episode.push_back(tag * 1000 + static_cast<std::uint64_t>(i) / 50);
    b.node.push_back(1 + i % 2);
    for (int d = 0; d < 4; ++d) {
      b.obs.push_back(static_cast<float>(tag) + 0.25f * static_cast<float>(i + d));
      b.next_obs.push_back(-static_cast<float>(i + d));
    }
    b.action.push_back(i % 25);
    b.reward.push_back(-0.01f * static_cast<float>(i));
    b.flags.push_back(static_cast<std::uint8_t>(i % 5 == 0 ? rl::kCut : 0));
    b.mask.push_back((std::uint64_t{1} << 25) - 1 - (tag % 7));
    b.next_mask.push_back((std::uint64_t{1} << 25) - 1);
    b.log_prob.push_back(-1.5f);
    b.value.push_back(0.5f * static_cast<float>(tag));
    b.conditions.push_back(static_cast<std::uint64_t>(i % 4));
    b.next_conditions.push_back(static_cast<std::uint64_t>((i + 1) % 4));
    b.policy_version.push_back(tag);
    b.estimator_version.push_back(tag + 1);
  }
  return b;
}

template <class F>
bool waitFor(F condition, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

}  // namespace

TEST(DdsLoopback, EveryTransitionBatchArrivesExactlyOnceAndUnchanged) {
  transport::TransportOptions o = testOptions(0);
  transport::Participant learner_side(o), actor_a(o), actor_b(o);
  transport::TransitionSubscriber subscriber(learner_side);
  transport::TransitionPublisher pa(actor_a, "actor-a"), pb(actor_b, "actor-b");
  ASSERT_TRUE(waitFor([&] { return pa.matchedReaders() > 0 && pb.matchedReaders() > 0; }, 10s)) << "no discovery";

  const int batches = 40;
  std::thread writer_a([&] {
    for (int k = 0; k < batches; ++k) pa.publish(makeBatch(256, static_cast<std::uint64_t>(k)));
  });
  std::thread writer_b([&] {
    for (int k = 0; k < batches; ++k) pb.publish(makeBatch(256, 100 + static_cast<std::uint64_t>(k)));
  });
  std::map<std::string, std::multiset<std::uint64_t>> seen;
  int received = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (received < 2 * batches && std::chrono::steady_clock::now() < deadline) {
    for (auto& r : subscriber.take(200ms)) {
      const std::uint64_t tag = (r.actor == "actor-a" ? 0 : 100) + r.sequence;
      const rl::TransitionBatch expected = makeBatch(256, tag);
      EXPECT_EQ(r.batch.obs, expected.obs) << r.actor << " " << r.sequence;
      EXPECT_EQ(r.batch.mask, expected.mask);
      EXPECT_EQ(r.batch.flags, expected.flags);
      EXPECT_EQ(r.batch.value, expected.value);
      EXPECT_EQ(r.batch.estimator_version, expected.estimator_version);
      seen[r.actor].insert(r.sequence);
      ++received;
    }
  }
  writer_a.join();
  writer_b.join();
  for (const char* actor : {"actor-a", "actor-b"}) {
    ASSERT_EQ(seen[actor].size(), static_cast<std::size_t>(batches)) << actor;
    std::uint64_t expected = 0;
    for (const auto s : seen[actor]) EXPECT_EQ(s, expected++) << actor << ": each sequence number once";
  }
  EXPECT_EQ(pa.published(), static_cast<std::uint64_t>(batches));
}

// A consumer gives taken batches back (recycle) so that later samples reuse their
// memory: a recycled batch of another size must never leak into the next one.
TEST(DdsLoopback, RecycledBatchesOfOtherSizesNeverChangeTheBatchesReceivedIntoThem) {
  transport::TransportOptions o = testOptions(50);
  transport::Participant learner_side(o), actor(o);
  transport::TransitionSubscriber subscriber(learner_side);
  transport::TransitionPublisher out(actor, "actor-a");
  ASSERT_TRUE(waitFor([&] { return out.matchedReaders() > 0; }, 10s)) << "no discovery";
  const int batches = 30;
  auto sizeOf = [](std::uint64_t k) { return k % 3 == 0 ? 300 : (k % 3 == 1 ? 7 : 64); };  // larger, then smaller
  std::thread writer([&] {
    for (int k = 0; k < batches; ++k)
      out.publish(makeBatch(sizeOf(static_cast<std::uint64_t>(k)), static_cast<std::uint64_t>(k)));
  });
  int received = 0, recycled = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (received < batches && std::chrono::steady_clock::now() < deadline) {
    for (auto& r : subscriber.take(100ms)) {
      const rl::TransitionBatch expected = makeBatch(sizeOf(r.sequence), r.sequence);
      EXPECT_EQ(r.batch.size(), expected.size()) << "batch " << r.sequence;
      EXPECT_EQ(r.batch.obs, expected.obs) << "batch " << r.sequence;
      EXPECT_EQ(r.batch.next_obs, expected.next_obs);
      EXPECT_EQ(r.batch.episode, expected.episode);
      EXPECT_EQ(r.batch.mask, expected.mask);
      EXPECT_EQ(r.batch.conditions, expected.conditions);
      EXPECT_EQ(r.batch.policy_version, expected.policy_version);
      EXPECT_EQ(r.sequence, static_cast<std::uint64_t>(received)) << "in order, once";
      ++received;
      if (r.sequence % 2 == 0) {  // half given back, half kept: both paths
        subscriber.recycle(std::move(r.batch));
        ++recycled;
      }
    }
  }
  writer.join();
  EXPECT_EQ(received, batches);
  EXPECT_EQ(recycled, batches / 2);
}

TEST(DdsLoopback, ALateReaderGetsTheNewestWeightsOfEveryNetwork) {
  transport::TransportOptions o = testOptions(100);
  transport::Participant learner(o);
  transport::WeightsPublisher publisher(learner);
  for (std::uint64_t v = 1; v <= 3; ++v) {
    publisher.publish("policy/Goal", {v, "mlp 4-64t-64t-25i", std::vector<float>(6000, static_cast<float>(v))});
    publisher.publish("estimator/node2", {v + 10, "mlp 4-128r-128r-25i", std::vector<float>(20000, -static_cast<float>(v))});
  }
  transport::Participant late_actor(o);
  transport::WeightsSubscriber subscriber(late_actor);
  std::map<std::string, nn::ParameterSnapshot> newest;
  ASSERT_TRUE(waitFor(
      [&] {
        for (auto& r : subscriber.take(100ms)) newest[r.owner] = r.snapshot;
        return newest.size() == 2;
      },
      10s))
      << "transient-local weights did not reach the late reader";
  EXPECT_EQ(newest["policy/Goal"].version, 3u);
  EXPECT_EQ(newest["policy/Goal"].values.size(), 6000u);
  EXPECT_EQ(newest["policy/Goal"].values[17], 3.0f);
  EXPECT_EQ(newest["estimator/node2"].version, 13u);
  EXPECT_EQ(newest["estimator/node2"].signature, "mlp 4-128r-128r-25i");
}

TEST(TransitionCheck, AMalformedBatchIsNamedAndNeverSent) {
  rl::TransitionBatch b = makeBatch(10, 1);
  EXPECT_NO_THROW(transport::checkTransitionBatch(b, "b"));
  b.mask.pop_back();
  try {
    transport::checkTransitionBatch(b, "actor x batch 3");
    FAIL();
  } catch (const transport::TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("actor x batch 3: field mask has 9 values, expected 10"), std::string::npos) << e.what();
  }
  transport::TransportOptions o = testOptions(50);
  transport::Participant p(o);
  transport::TransitionPublisher publisher(p, "actor-x");
  EXPECT_THROW(publisher.publish(b), transport::TransportError);
  EXPECT_EQ(publisher.published(), 0u);
}

// The bytes of a sample as DDS carries them: what one side encodes the other
// decodes; bytes that are no sample are a TransportError, not an exception of the
// CDR decoder (a wrong encapsulation byte threw BadParamException out of the
// reader's take(): found by fuzz_transition_sample).
TEST(TransitionSample, EncodesAndDecodesAndBytesThatAreNoSampleAreANamedError) {
  const rl::TransitionBatch b = makeBatch(10, 2);
  const std::vector<std::uint8_t> bytes = transport::encodeTransitionSample(b, "actor-3", 41, 2);
  const transport::ReceivedTransitions r = transport::decodeTransitionSample(bytes);
  EXPECT_EQ(r.actor, "actor-3");
  EXPECT_EQ(r.sequence, 41u);
  EXPECT_EQ(r.stage, 2u);
  EXPECT_EQ(r.batch.obs, b.obs);
  EXPECT_EQ(r.batch.mask, b.mask);
  EXPECT_EQ(r.batch.estimator_version, b.estimator_version);

  std::vector<std::uint8_t> bad_encapsulation = bytes;
  bad_encapsulation[0] = 7;  // the encapsulation's first byte must be 0
  EXPECT_THROW(transport::decodeTransitionSample(bad_encapsulation), transport::TransportError);
  const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2));
  EXPECT_THROW(transport::decodeTransitionSample(cut), transport::TransportError);
  EXPECT_THROW(transport::decodeTransitionSample({}), transport::TransportError);

  rl::TransitionBatch short_mask = b;
  short_mask.mask.pop_back();
  EXPECT_THROW(transport::encodeTransitionSample(short_mask, "actor-3", 43, 2), transport::TransportError)
      << "an actor never sends a batch whose arrays disagree";
}

TEST(DdsLoopback, TheShippedXmlProfileLoadsAndCarriesWeights) {
  transport::TransportOptions o = testOptions(150);
  o.profiles_file = std::string(CBTRL_SOURCE_DIR) + "/deploy/fastdds/local_profiles.xml";
  transport::Participant a(o), b(o);
  transport::WeightsSubscriber subscriber(b);
  transport::WeightsPublisher publisher(a);
  publisher.publish("policy/Safety", {7, "mlp 4-64t-64t-25i", std::vector<float>(100, 1.0f)}, 3);
  std::vector<transport::ReceivedWeights> got;
  ASSERT_TRUE(waitFor(
      [&] {
        for (auto& x : subscriber.take(100ms)) got.push_back(x);
        return !got.empty();
      },
      10s));
  EXPECT_EQ(got[0].owner, "policy/Safety");
  EXPECT_EQ(got[0].snapshot.version, 7u);
  EXPECT_EQ(got[0].stage, 3u);
  o.profiles_file = "/nonexistent/profiles.xml";
  EXPECT_THROW(transport::Participant bad(o), transport::TransportError);
}

TEST(DdsLoopback, ALateProcessGetsTheCurrentRunControlAndEveryProcessesNewestStats) {
  transport::TransportOptions o = testOptions(100);
  transport::Participant coordinator(o);
  transport::ControlPublisher control(coordinator);
  transport::StatsPublisher stats(coordinator);
  transport::RunControl c;
  c.run = "run-a";
  c.stage = 0;
  c.learning_controller = "Safety";
  control.publish(c);
  c.stage = 1;
  c.learning_controller = "Goal";
  c.policy_versions = {{"Safety", 49}, {"Goal", 0}};
  control.publish(c);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    transport::ProcessStats s;
    s.process = "actor-" + std::to_string(k % 2);
    s.env_steps = 100 * k;
    s.eval_success = 0.5;
    s.finished = k == 3;
    s.violations_by_stage = std::vector<std::uint64_t>(k, 7 * k);  // the final counts of every stage so far
    stats.publish(s);
  }
  transport::Participant late(o);
  transport::ControlSubscriber control_in(late);
  transport::StatsSubscriber stats_in(late);
  std::optional<transport::RunControl> got;
  ASSERT_TRUE(waitFor(
      [&] {
        for (auto& x : control_in.take(100ms)) got = std::move(x);
        return got.has_value();
      },
      10s))
      << "transient-local control did not reach the late process";
  EXPECT_EQ(got->run, "run-a");
  EXPECT_EQ(got->stage, 1u);
  EXPECT_EQ(got->learning_controller, "Goal");
  ASSERT_EQ(got->policy_versions.size(), 2u);
  EXPECT_EQ(got->policy_versions[0], (std::pair<std::string, std::uint64_t>{"Safety", 49}));
  EXPECT_FALSE(got->stop);
  std::map<std::string, transport::ProcessStats> newest;
  ASSERT_TRUE(waitFor(
      [&] {
        for (auto& s : stats_in.take(100ms)) newest[s.process] = s;
        return newest.size() == 2;
      },
      10s));
  EXPECT_EQ(newest["actor-1"].env_steps, 300u);  // k = 3, the newest of its key
  EXPECT_TRUE(newest["actor-1"].finished);
  EXPECT_EQ(newest["actor-1"].violations_by_stage, (std::vector<std::uint64_t>{21, 21, 21}));
  EXPECT_EQ(newest["actor-0"].env_steps, 200u);
  EXPECT_EQ(newest["actor-0"].violations_by_stage, (std::vector<std::uint64_t>{14, 14}));
  EXPECT_EQ(newest["actor-0"].eval_success, 0.5);
}

TEST(DdsLoopback, AFinalReportIsAcknowledgedOnlyOnceEveryConsumerOfTheTransitionsHoldsIt) {
  // An actor that publishes its final statistics and exits at once loses them if
  // the consumers' readers had not matched its writer yet. acknowledgedBy() waits
  // for a reader of each named participant and its acknowledgment.
  transport::TransportOptions o = testOptions(150);
  transport::Participant actor(o);
  transport::TransitionPublisher transitions(actor, "actor-r");
  transport::StatsPublisher stats(actor);
  transport::ProcessStats report;
  report.process = "actor-r";
  report.finished = true;
  report.batches_published = 3;
  stats.publish(report);  // before any consumer exists
  EXPECT_TRUE(transitions.readerParticipants().empty());
  EXPECT_FALSE(stats.acknowledgedBy({"01.0f.00.00.00.00.00.00.00.00.00.00"}, 200ms)) << "no such participant";

  transport::Participant learner(o), trainer(o);
  transport::TransitionSubscriber learner_transitions(learner), trainer_transitions(trainer);
  transport::StatsSubscriber learner_stats(learner), trainer_stats(trainer);
  ASSERT_TRUE(waitFor([&] { return transitions.matchedReaders() == 2; }, 10s));
  const std::vector<std::string> consumers = transitions.readerParticipants();
  ASSERT_EQ(consumers.size(), 2u);
  EXPECT_NE(consumers[0], consumers[1]);
  ASSERT_TRUE(stats.acknowledgedBy(consumers, 10s));
  // Acknowledged means held: each consumer has the report without waiting.
  for (transport::StatsSubscriber* in : {&learner_stats, &trainer_stats}) {
    const std::vector<transport::ProcessStats> got = in->take(0ms);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_TRUE(got[0].finished);
    EXPECT_EQ(got[0].batches_published, 3u);
  }
}

TEST(DdsLoopback, BatchesCarryTheirStageAndAreAcknowledged) {
  transport::TransportOptions o = testOptions(150);
  transport::Participant a(o), b(o);
  transport::TransitionSubscriber in(b);
  transport::TransitionPublisher out(a, "actor-s");
  ASSERT_TRUE(waitFor([&] { return out.matchedReaders() > 0; }, 10s));
  out.publish(makeBatch(16, 1), 0);
  out.publish(makeBatch(16, 2), 4);
  EXPECT_TRUE(out.waitForAcknowledgments(10s));
  std::vector<transport::ReceivedTransitions> got;
  ASSERT_TRUE(waitFor(
      [&] {
        for (auto& r : in.take(50ms)) got.push_back(std::move(r));
        return got.size() == 2;
      },
      10s));
  EXPECT_EQ(got[0].stage, 0u);
  EXPECT_EQ(got[1].stage, 4u);
  EXPECT_EQ(got[1].sequence, 1u);
}

TEST(DdsLoopback, RunsOnOneDomainInOtherPartitionsNeverSeeEachOther) {
  // Two runs' processes on one domain: each run's messages reach its own readers
  // only. The first run's name has DDS wildcards, which must not match the second.
  transport::TransportOptions run_a = testOptions(50), run_b = run_a;
  run_a.partition += ":/runs/a*";
  run_b.partition += ":/runs/ab";
  EXPECT_EQ(transport::literalPartition("/runs/a*[?]\\x"), "/runs/a_____x");
  transport::Participant a_writer(run_a), a_reader(run_a), b_reader(run_b);
  transport::TransitionPublisher transitions_out(a_writer, "actor-0");
  transport::WeightsPublisher weights_out(a_writer);
  transport::TransitionSubscriber a_transitions(a_reader), b_transitions(b_reader);
  transport::WeightsSubscriber a_weights(a_reader), b_weights(b_reader);
  ASSERT_TRUE(waitFor([&] { return transitions_out.matchedReaders() > 0; }, 10s)) << "no discovery within run a";
  weights_out.publish("controller/Goal/0", {5, "mlp 4-64t-64t-25i", std::vector<float>(64, 1.0f)});
  for (int k = 0; k < 3; ++k) transitions_out.publish(makeBatch(32, static_cast<std::uint64_t>(k)));
  int a_batches = 0, a_networks = 0;
  ASSERT_TRUE(waitFor(
      [&] {
        a_batches += static_cast<int>(a_transitions.take(20ms).size());
        a_networks += static_cast<int>(a_weights.take(0ms).size());
        return a_batches == 3 && a_networks == 1;
      },
      10s))
      << a_batches << " batches and " << a_networks << " networks reached run a's reader";
  // By now run b's reader has long discovered run a's participant (same domain,
  // same host); it must have matched none of its writers.
  EXPECT_TRUE(transitions_out.waitForAcknowledgments(5s));
  EXPECT_EQ(transitions_out.matchedReaders(), 1) << "only run a's reader";
  EXPECT_EQ(b_transitions.matchedWriters(), 0);
  EXPECT_TRUE(b_transitions.take(500ms).empty());
  EXPECT_TRUE(b_weights.take(0ms).empty());
}
