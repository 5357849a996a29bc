#pragma once
// The baseline of bench_transport: the same TransitionBatch messages through a
// bare Fast DDS writer/reader pair (no conversion from or to rl::TransitionBatch),
// with the same QoS and the shipped local-only XML profile.
#include <string>

/// Batches per second for `batches` samples of `transitions` transitions each.
double bareDdsTransitionRate(int domain, int transitions, int batches, const std::string& profiles_file);
