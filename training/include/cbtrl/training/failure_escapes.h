#pragma once
// Could a failure have been avoided, and did the mask know? Runs a stage's
// controller in its set-up (under its node's mask for CBTRL, as it trained) and,
// for every episode that ends in a failure (the warehouse's emergency stop), goes
// back k steps and tries short open-loop programs: the first two action factors
// (the warehouse's wheels) held at each pair of levels, the other factors (arm,
// suction) as the controller chose them there, for the whole horizon or for 5,
// 10 or 20 steps and then both at the top or both at the bottom level. A failure is escapable at k if one
// of them keeps the episode from failing for `horizon` steps. Beside that: whether
// the mask was still open there, and whether it allowed the first action of the
// escape found. The environment must replay a seed's episode exactly (both do;
// a replay that differs is an error). The warehouse's Move mask, for one, closed
// 2 s before stops that were still escapable, and its fallback did not escape
// (docs/results/warehouse).

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cbtrl/training/run_setup.h"

namespace cbtrl::training {

struct EscapeOptions {
  std::string setup;                                 ///< a flat stage's set-up; that stage's controller acts
  int episodes = 200;                                ///< episode e starts from seed + e
  std::uint64_t seed = 777;                          ///< also the policy's sampling stream
  int horizon = 80;                                  ///< steps an escape must last without a failure
  std::vector<int> lead_steps = {1, 5, 10, 20, 40};  ///< k: the escape starts k steps before the failing step
};

struct LeadEscapes {
  int lead = 0;
  long failures = 0;        ///< failures at least k steps into their episode
  long escapable = 0;       ///< ... of them, where some program escaped
  long mask_open = 0;       ///< ... where the mask allowed an action without falling back (all, unmasked)
  long escape_allowed = 0;  ///< ... where it allowed the first action of the escape found
};

struct EscapeCheck {
  std::string setup, controller, node;  ///< node: the masking node, empty when unmasked
  float threshold = 0;
  int episodes = 0, horizon = 0, programs = 0;
  long successes = 0, timeouts = 0, failures = 0;
  long steps = 0, mask_fallbacks = 0;  ///< steps acted, and those where the mask was empty
  std::vector<LeadEscapes> leads;
};

/// Throws std::invalid_argument for a set-up no flat stage trains in, or an
/// environment whose actions are not a product of at least two factors.
EscapeCheck checkFailureEscapes(const RunContext& run, const EscapeOptions& options);
nlohmann::ordered_json toJson(const EscapeCheck& check);
std::string toMarkdown(const EscapeCheck& check);

}  // namespace cbtrl::training
