#pragma once
// The baseline of bench_transport: the same TransitionBatch messages through a
// bare Fast DDS writer/reader pair (no conversion from or to rl::TransitionBatch),
// with the same QoS and the shipped local-only XML profile.
#include <functional>
#include <string>

/// Batches per second for `batches` samples of `transitions` transitions each.
double bareDdsTransitionRate(int domain, int transitions, int batches, const std::string& profiles_file);

/// The writer's half of the pair, for a reader in another process: waits for the
/// reader, calls `started`, writes `batches` samples and waits for their
/// acknowledgments.
void bareDdsWriter(int domain, int transitions, int batches, const std::string& profiles_file,
                   const std::function<void()>& started);

/// The reader's half: returns once it has taken `batches` samples.
void bareDdsReader(int domain, int batches, const std::string& profiles_file);
