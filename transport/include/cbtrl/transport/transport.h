#pragma once
// DDS transport of the learning messages (docs/transport.md): transition batches
// from actors, versioned network weights to actors, on topics of one domain.
// Readers take samples on the caller's thread (a wait set), never in DDS
// listener callbacks, so no learning work runs on DDS threads.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "cbtrl/nn/parameter_snapshot.h"
#include "cbtrl/rl/transition_batch.h"

namespace cbtrl::transport {

/// A message that cannot be sent or was received malformed; says which and why.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where a participant's traffic goes (docs/deploy.md).
enum class Network {
  Local,  ///< this host only: shared memory + UDP on 127.0.0.1 (the default; a local launch)
  Udp,    ///< UDPv4 on one interface (or all), no shared memory: processes on other hosts
};
/// "local" or "udp"; throws TransportError naming the word otherwise.
Network parseNetwork(const std::string& word);

/// One Fast DDS Discovery Server: its address and its id (its position in the
/// list, as `fast-discovery-server -i ID` takes it; its GUID prefix follows from it).
struct DiscoveryServer {
  std::string ip;
  int port = 11811;
  int id = 0;
};
/// "HOST:PORT[;HOST:PORT...]" (',' separates too; PORT defaults to 11811), the form
/// of ROS_DISCOVERY_SERVER; a HOST that is a name is resolved to its IPv4 address
/// now. Throws TransportError naming the entry that does not parse or resolve.
std::vector<DiscoveryServer> parseDiscoveryServers(const std::string& list);

struct TransportOptions {
  int domain_id = 0;
  Network network = Network::Local;
  /// Network::Udp: the IPv4 address of the interface to use; empty: every interface.
  std::string interface_address;
  /// Discovery through these servers instead of multicast (Network::Udp). The
  /// participant waits up to discovery_timeout for one of them to answer and
  /// throws a TransportError naming the addresses if none does.
  std::vector<DiscoveryServer> discovery_servers;
  std::chrono::seconds discovery_timeout{30};
  /// Fast DDS XML profiles (deploy/fastdds/*.xml). Empty: the built-in local-only
  /// settings (shared memory + UDP on 127.0.0.1, large buffers).
  std::string profiles_file;
  std::string name = "cbtrl";
  /// The DDS partition of every topic this participant writes and reads. Endpoints
  /// of another partition never match, so runs sharing a domain by accident never
  /// see each other's messages (the processes of a run use the run id). Empty: the
  /// default partition. DDS wildcards in it (* ? [ ]) are taken literally.
  std::string partition;
  /// The built-in settings only: false leaves shared memory out (UDP on 127.0.0.1
  /// alone). A process restarted after its predecessor was killed uses this:
  /// Fast DDS 2.9's shared-memory ports are not robust to a process killed while
  /// it writes into them, and a new participant can block on what it left.
  bool shared_memory = true;
  /// DDS Security (docs/security.md): the directory scripts/make-certs.sh made and
  /// this participant's role in it ("learner", "feasibility", "actor",
  /// "launcher"). Empty: no security. With it only participants with a
  /// certificate of the run's CA join, every topic is encrypted, and the role's
  /// permissions say which topics it may write and read.
  std::string security_dir;
  std::string security_role;
};

/// `name` as a DDS partition that matches only itself: wildcard characters become '_'.
std::string literalPartition(const std::string& name);

class Participant {
 public:
  explicit Participant(const TransportOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// Checks that every array of a batch has the length its size() and widths imply;
/// throws TransportError naming the field.
void checkTransitionBatch(const rl::TransitionBatch& batch, const std::string& where);

struct ReceivedTransitions {
  std::string actor;
  std::uint64_t sequence = 0;
  std::uint32_t stage = 0;  ///< the run stage it was collected in
  rl::TransitionBatch batch;
};

/// One TransitionBatch sample as DDS carries it (CDR with its encapsulation, the
/// bytes a DataWriter sends and a DataReader deserialises), for tests and fuzzing.
std::vector<std::uint8_t> encodeTransitionSample(const rl::TransitionBatch& batch, const std::string& actor,
                                                 std::uint64_t sequence, std::uint32_t stage);
/// The reader's side, as TransitionSubscriber::take decodes: throws TransportError
/// on bytes that are no TransitionBatch sample; the arrays are not checked (see take).
ReceivedTransitions decodeTransitionSample(std::span<const std::uint8_t> serialized);

/// Reliable, KEEP_ALL (no silent loss); a full history blocks, then retries.
class TransitionPublisher {
 public:
  /// Sequence numbers begin at `first_sequence`: an actor that joins again as a
  /// new participant goes on from its previous writer's (the readers count batches
  /// by actor and sequence, exactly once).
  TransitionPublisher(Participant& participant, std::string actor, std::uint64_t first_sequence = 0);
  ~TransitionPublisher();
  /// Sends one batch, collected in `stage`, with the next sequence number.
  void publish(const rl::TransitionBatch& batch, std::uint32_t stage = 0);
  /// The same without copying the batch: its arrays are lent to the DDS sample for
  /// the write and are back, unchanged, when this returns (or throws).
  void publish(rl::TransitionBatch& batch, std::uint32_t stage = 0);
  std::uint64_t published() const;
  /// Waits until every matched reader acknowledged every batch; false on timeout.
  bool waitForAcknowledgments(std::chrono::milliseconds limit);
  /// Readers currently matched (for start-up: wait until the learner is there).
  int matchedReaders() const;
  /// The participants of the readers currently matched (the learner, the feasibility
  /// trainer), as keys that StatsPublisher::acknowledgedBy takes.
  std::vector<std::string> readerParticipants() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class TransitionSubscriber {
 public:
  explicit TransitionSubscriber(Participant& participant);
  ~TransitionSubscriber();
  /// Waits up to `wait` for data, then takes everything available, as sent: the
  /// arrays are not checked here (the consumer's BatchGate does, and drops and
  /// counts a malformed batch under its sender's name). Bytes that are no
  /// TransitionBatch never get here: the reader drops them.
  std::vector<ReceivedTransitions> take(std::chrono::milliseconds wait);
  /// Gives a taken batch's memory back: later samples are deserialised into its
  /// arrays instead of newly allocated ones (a reader that frees and allocates
  /// 16 arrays a batch spends most of its time in page faults; docs/performance.md).
  void recycle(rl::TransitionBatch&& batch);
  int matchedWriters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reliable, TRANSIENT_LOCAL, KEEP_LAST 1 per owner: a late or restarted reader
/// gets the newest version of every network at once.
class WeightsPublisher {
 public:
  explicit WeightsPublisher(Participant& participant);
  ~WeightsPublisher();
  /// `stage`: the run stage the network was made in (estimators: trained for it).
  void publish(const std::string& owner, const nn::ParameterSnapshot& snapshot, std::uint32_t stage = 0);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ReceivedWeights {
  std::string owner;
  std::uint32_t stage = 0;
  nn::ParameterSnapshot snapshot;
};

class WeightsSubscriber {
 public:
  explicit WeightsSubscriber(Participant& participant);
  ~WeightsSubscriber();
  /// Networks received since the last call.
  std::vector<ReceivedWeights> take(std::chrono::milliseconds wait);
  /// Writers currently matched (the learner, the feasibility trainer).
  int matchedWriters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What the run is doing; published by the learner, the run's coordinator.
struct RunControl {
  std::string run;  ///< run id: processes ignore control of other runs
  std::uint32_t stage = 0;
  std::string learning_controller;
  bool stop = false;  ///< every stage is done: actors finish and report
  /// Policy versions an actor must hold before it collects in this stage.
  std::vector<std::pair<std::string, std::uint64_t>> policy_versions;
  /// 0 for the run's first learner, k after its k-th restart: an actor that sees
  /// it change begins the stage again with the new learner.
  std::uint32_t learner_incarnation = 0;
};

/// Reliable, TRANSIENT_LOCAL, KEEP_LAST 1: a late process gets the current stage.
class ControlPublisher {
 public:
  explicit ControlPublisher(Participant& participant);
  ~ControlPublisher();
  void publish(const RunControl& control);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ControlSubscriber {
 public:
  explicit ControlSubscriber(Participant& participant);
  ~ControlSubscriber();
  /// The controls received since the last call, oldest first: any writer in the
  /// partition can publish one, so the receiver picks the newest that fits its
  /// run (the reader keeps the 16 newest). A sample that cannot be one (lists of
  /// different lengths) is dropped and counted.
  std::vector<RunControl> take(std::chrono::milliseconds wait);
  long malformed() const;
  /// Writers currently matched (the learner).
  int matchedWriters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Progress of one process, for the launcher's view and the exactly-once checks.
struct ProcessStats {
  std::string process;  ///< "learner", "feasibility", "actor-0", ...
  std::string run;
  std::uint32_t stage = 0;
  std::uint64_t env_steps = 0;
  std::uint64_t episodes = 0, successes = 0, violations = 0, mask_fallbacks = 0;  ///< actors: this stage's
  double episode_return_sum = 0;                                                  ///< actors: this stage's
  std::uint64_t policy_version = 0, estimator_version = 0;
  std::uint64_t batches_published = 0;                  ///< actors
  std::uint64_t controller_steps = 0, stage_steps = 0;  ///< learner: this stage's
  double eval_success = -1;                             ///< learner: last evaluation, -1 if none
  double steps_per_second = 0;
  bool finished = false;  ///< the process has sent everything and ends
  /// Actors: the violations of the episodes finished in each stage so far, indexed
  /// by stage; unlike `violations` never reset, so the final message has them all.
  std::vector<std::uint64_t> violations_by_stage;
  /// Actors: the progression index (1-based, 0: none) that acted last in each
  /// environment slot, and how many steps each index 0..n has acted in this run.
  std::vector<std::int32_t> active_nodes;
  std::vector<std::uint64_t> node_steps;
  /// Learner: batches received and not yet learned from; feasibility trainer: estimator updates owed.
  std::uint64_t queue_depth = 0;
  /// Actors: the actor this one replaces (it died and was restarted under a new
  /// id), or empty. Consumers no longer wait for the replaced one to finish.
  std::string supersedes;
};

/// Reliable, TRANSIENT_LOCAL, KEEP_LAST 1 per process.
class StatsPublisher {
 public:
  explicit StatsPublisher(Participant& participant);
  ~StatsPublisher();
  void publish(const ProcessStats& stats);
  /// Waits up to `limit` until a reader of each of `participants` (as
  /// TransitionPublisher::readerParticipants names them) is matched and every
  /// matched reader has acknowledged what was published: a process that exits
  /// after its last statistics must not take them with it.
  bool acknowledgedBy(const std::vector<std::string>& participants, std::chrono::milliseconds limit);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class StatsSubscriber {
 public:
  explicit StatsSubscriber(Participant& participant);
  ~StatsSubscriber();
  std::vector<ProcessStats> take(std::chrono::milliseconds wait);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cbtrl::transport
