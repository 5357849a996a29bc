#pragma once
// An algorithm's settings, described once: each settings struct lists its fields
// (key, member, allowed range) in fields(), and the config reader, the config
// writer and the defaults all go through that one list. The config section of an
// algorithm is its name (`ppo:`, `dqn:`); training/ knows no algorithm's fields.

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace cbtrl::learner {

/// The values a number may take: [lo, hi] (or open at either end), never NaN.
struct ValueRange {
  double lo = -1e15, hi = 1e15;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const { return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
  /// "[1, 10000]", "(0, 1]".
  std::string describe() const;
};

inline constexpr double kUnbounded = 1e15;
inline constexpr ValueRange kProbabilityRange{0, 1};
inline constexpr ValueRange kDiscountRange{0, 1, true, false};      // (0, 1]
inline constexpr ValueRange kLearningRateRange{0, 1, true, false};  // (0, 1]
inline constexpr ValueRange kNonNegativeRange{0, kUnbounded};
inline constexpr ValueRange kLayerWidthRange{1, 16384};  // allocates: bounded

/// What a field list is read with: the config's reader (each call takes the key's
/// value and checks its range), its writer (each call writes the value).
class SettingsFields {
 public:
  virtual ~SettingsFields() = default;
  virtual void field(const char* key, float& value, ValueRange range) = 0;
  virtual void field(const char* key, int& value, ValueRange range) = 0;
  virtual void field(const char* key, std::vector<int>& values, ValueRange range) = 0;  ///< each element in range
  virtual void field(const char* key, bool& value) = 0;
  virtual void field(const char* key, std::string& value) = 0;
};

class AlgorithmSettings {
 public:
  virtual ~AlgorithmSettings() = default;
  virtual std::unique_ptr<AlgorithmSettings> clone() const = 0;
  /// Every setting, once, in the order the resolved config lists them.
  virtual void fields(SettingsFields& f) = 0;
  /// What the ranges cannot say (a value that must be one of some names): the
  /// key and the problem ("head 'x' is not one of flat, factored"), or empty.
  virtual std::string error() const { return {}; }
  /// On-policy algorithms: the controller's own transitions one update learns
  /// from, which the actors share out (PPO's batch_transitions); 0 otherwise.
  virtual long transitionsPerUpdate() const { return 0; }
};

/// The copyable clone-on-copy base of a settings struct S: S derives from
/// SettingsOf<S> and defines fields() (and error() if it needs to).
template <class S>
class SettingsOf : public AlgorithmSettings {
 public:
  std::unique_ptr<AlgorithmSettings> clone() const override { return std::make_unique<S>(static_cast<const S&>(*this)); }
};

}  // namespace cbtrl::learner
