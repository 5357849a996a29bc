#include "cbtrl/training/train_config.h"

#include "cbtrl/io/bounded_file.h"
#include "cbtrl/learner/algorithms.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <type_traits>
#include <utility>
#include <set>
#include <sstream>
#include <stdexcept>

namespace cbtrl::training {

std::string toString(Method m) {
  switch (m) {
    case Method::Standard:
      return "standard";
    case Method::Btrl:
      return "btrl";
    case Method::BtPenalty:
      return "bt_penalty";
    case Method::Cbtrl:
      return "cbtrl";
  }
  return "?";
}

namespace {

// A value as the user wrote it: a scalar verbatim, a list or map in flow style.
std::string shown(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

Method methodFrom(const std::string& s, const std::string& where) {
  if (s == "standard") return Method::Standard;
  if (s == "btrl") return Method::Btrl;
  if (s == "bt_penalty") return Method::BtPenalty;
  if (s == "cbtrl") return Method::Cbtrl;
  throw std::runtime_error(where + ": method '" + s + "' is not one of standard, btrl, bt_penalty, cbtrl");
}

// The values a setting may take: [lo, hi] (or open at either end), never NaN.
using Range = learner::ValueRange;
constexpr double kHuge = 1e15;
const Range kCount{1, kHuge};  // a number of steps, updates, episodes
const Range kNonNegative{0, kHuge};
const Range kProbability = learner::kProbabilityRange;
const Range kLearningRate = learner::kLearningRateRange;
const Range kLayerWidth = learner::kLayerWidthRange;
const Range kEnvironments{1, 4096};

// Keys set on the command line (--set), named as MapReader names them
// ("ppo.gamma", "stages[2].steps"): errors about them name the override, not a line.
struct Overrides {
  std::vector<std::string> keys;
  bool covers(const std::string& what) const {
    for (const auto& k : keys) {
      // The key itself, something inside what it set, or what contains it.
      if (what == k || what.rfind(k + ".", 0) == 0 || what.rfind(k + "[", 0) == 0 || k.rfind(what + ".", 0) == 0 ||
          k.rfind(what + "[", 0) == 0) {
        return true;
      }
    }
    return false;
  }
};

// KEY=VALUE: KEY is dotted map keys with list indices ("stages[1].steps", or
// "stages.1.steps"); VALUE is YAML ("1e-4", "[64, 64]", "{epochs: 3}"). Maps on
// the way are created; list elements must exist.
std::string applyOverride(YAML::Node& root, const std::string& assignment, const std::string& source) {
  const std::string where = source + ": --set " + assignment;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw std::runtime_error(where + ": expected KEY=VALUE");
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(where + ": the value is not YAML: " + e.msg);
  }
  // Segments: names and [indices], in order.
  std::vector<std::string> segments;
  std::string name;
  for (std::size_t i = 0; i < key.size(); ++i) {
    const char ch = key[i];
    if (ch == '.' || ch == '[') {
      if (!name.empty()) segments.push_back(name), name.clear();
      if (ch == '[') {
        const auto close = key.find(']', i);
        if (close == std::string::npos) throw std::runtime_error(where + ": unclosed [");
        // Built in steps: "[" + std::string&& trips GCC 12's -Wrestrict (a false positive).
        std::string index(1, '[');
        index.append(key, i + 1, close - i - 1);
        index.push_back(']');
        segments.push_back(std::move(index));
        i = close;
      }
    } else {
      name += ch;
    }
  }
  if (!name.empty()) segments.push_back(name);
  if (segments.empty()) throw std::runtime_error(where + ": no key");
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  YAML::Node at = root;
  std::string path;  // as MapReader names it
  for (std::size_t s = 0; s < segments.size(); ++s) {
    std::string seg = segments[s];
    const bool all_digits = !seg.empty() && seg.find_first_not_of("0123456789") == std::string::npos;
    if (at.IsSequence() && all_digits) seg.insert(seg.begin(), '['), seg.push_back(']');  // Hydra's stages.1.steps
    const bool last = s + 1 == segments.size();
    if (seg.front() == '[') {
      const std::string digits = seg.substr(1, seg.size() - 2);
      if (!at.IsSequence()) throw std::runtime_error(where + ": " + (path.empty() ? "the document" : path) + " is not a list");
      if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) {
        throw std::runtime_error(where + ": '" + seg + "' is not a list index");
      }
      const std::size_t index = std::stoul(digits);
      if (index >= at.size()) {
        throw std::runtime_error(where + ": " + path + " has " + std::to_string(at.size()) + " elements");
      }
      path += seg;
      if (last)
        at[index] = value;
      else
        at.reset(at[index]);
    } else {
      if (!at.IsMap() && !at.IsNull())
        throw std::runtime_error(where + ": " + (path.empty() ? "the document" : path) + " is not a map");
      path += (path.empty() ? "" : ".") + seg;
      if (last) {
        at[seg] = value;
      } else {
        if (!at[seg] || at[seg].IsNull()) at[seg] = YAML::Node(YAML::NodeType::Map);
        at.reset(at[seg]);
      }
    }
  }
  return path;
}

// Reads one YAML map strictly: every key must be consumed, every value convert
// and lie in its range, no key twice.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& source, const Overrides* overrides = nullptr)
      : node_(node), path_(std::move(path)), source_(source), overrides_(overrides) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(path_.empty() ? "the document" : path_, node_, "must be a map");
    if (node_ && node_.IsMap()) {
      std::set<std::string> keys;
      for (const auto& kv : node_) {
        // A key that is itself a map or a list ("? {a: 1}: x") is no setting's name;
        // as<std::string>() would throw yaml-cpp's bad conversion without the file.
        if (!kv.first.IsScalar()) fail(path_.empty() ? "a key" : path_ + " has a key that", kv.first, "is not a name");
        const auto key = kv.first.as<std::string>();
        if (!keys.insert(key).second) fail(name(key.c_str()), kv.first, "is given twice");
      }
    }
  }

  /// As get(), and the value (each element of a list) must lie in `range`.
  template <class T>
  void get(const char* key, T& out, const Range& range) {
    get(key, out);
    if (!node_ || !node_[key] || node_[key].IsNull()) return;
    auto check = [&](double v) {
      if (!range.contains(v)) fail(name(key), node_[key], "must be in " + range.describe() + ", not " + shown(node_[key]));
    };
    if constexpr (std::is_arithmetic_v<T>) {
      check(static_cast<double>(out));
    } else {
      for (const auto& v : out) check(static_cast<double>(v));
      if (out.size() > 64) fail(name(key), node_[key], "has more than 64 elements");
    }
  }

  template <class T>
  void get(const char* key, T& out) {
    seen_.insert(key);
    if (!node_) return;
    const YAML::Node v = node_[key];
    if (!v || v.IsNull()) return;  // absent or `key: ~`: keep the default
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      fail(name(key), v, "has the wrong type");
    }
  }

  MapReader child(const char* key) {
    seen_.insert(key);
    return MapReader(node_ ? node_[key] : YAML::Node(YAML::NodeType::Undefined), name(key), source_, overrides_);
  }

  YAML::Node raw(const char* key) {
    seen_.insert(key);
    return node_ ? node_[key] : YAML::Node();
  }

  void finish() const {
    if (!node_ || node_.IsNull()) return;
    for (const auto& kv : node_) {
      const auto key = kv.first.as<std::string>();
      if (!seen_.count(key)) fail(name(key.c_str()), kv.first, "is not a known setting");
    }
  }

  std::string name(const char* key) const { return path_.empty() ? key : path_ + "." + key; }
  [[noreturn]] void fail(const std::string& what, const YAML::Node& at, const std::string& message) const {
    if (overrides_ && overrides_->covers(what)) throw std::runtime_error(source_ + ": --set " + what + " " + message);
    throw std::runtime_error(source_ + ":" + std::to_string(at.Mark().line + 1) + ": " + what + " " + message);
  }
  const std::string& source() const { return source_; }
  const Overrides* overrides() const { return overrides_; }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& source_;
  const Overrides* overrides_;
  std::set<std::string> seen_;
};

template <class T>
void requirePositive(const MapReader& r, const char* key, T value) {
  if (!(value > 0)) throw std::runtime_error(r.source() + ": " + r.name(key) + " must be positive");
}

// Line (1-based) of the first byte that is not part of well-formed UTF-8, or is
// a control character other than tab, line feed and carriage return; 0 if none.
// A YAML stream is printable UTF-8; yaml-cpp takes other bytes in and writes them
// back changed, so that a config holding them read back as another config
// (fuzz_train_config: a 0xff byte, a NUL).
int firstNonTextLine(std::string_view text) {
  int line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') ++line;
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) return line;
    const int extra = c < 0x80 ? 0 : (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : -1;
    if (extra < 0 || (extra > 0 && i + static_cast<std::size_t>(extra) >= text.size())) return line;
    std::uint32_t code = extra == 0 ? c : c & (0x3F >> extra);
    for (int k = 1; k <= extra; ++k) {
      const auto d = static_cast<unsigned char>(text[i + static_cast<std::size_t>(k)]);
      if ((d >> 6) != 0x2) return line;
      code = (code << 6) | (d & 0x3F);
    }
    // Overlong forms, surrogates and code points past U+10FFFF are not UTF-8.
    static constexpr std::uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (code < kMin[extra] || (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF) return line;
    i += 1 + static_cast<std::size_t>(extra);
  }
  return 0;
}

// The same for every scalar after parsing: a double-quoted escape ("\0", "\x01")
// puts a control character into a value.
void requirePrintableScalars(const YAML::Node& root, const std::string& source) {
  std::vector<YAML::Node> todo = {root};  // a stack, not recursion: documents may nest deeply
  while (!todo.empty()) {
    const YAML::Node n = todo.back();
    todo.pop_back();
    if (n.IsScalar()) {
      if (firstNonTextLine(n.Scalar())) {
        throw std::runtime_error(source + ":" + std::to_string(n.Mark().line + 1) +
                                 ": a value that is not printable UTF-8 text (a control character?)");
      }
    } else if (n.IsSequence()) {
      for (const auto& e : n) todo.push_back(e);
    } else if (n.IsMap()) {
      for (const auto& kv : n) {
        todo.push_back(kv.first);
        todo.push_back(kv.second);
      }
    }
  }
}

// One list of fields for each section of the config: the parser reads each field
// with its range, the emitter writes it (toYaml), in this order. A new setting is
// one line here and its member in train_config.h. f(key, member) or f(key, member,
// range) for a number or a list of numbers. The algorithms' sections are their
// settings' own lists (learner/algorithm_settings.h).
// The feasibility section up to its threshold; node_thresholds (a map) follows it.
template <class Feasibility, class F>
void feasibilityFields(Feasibility& c, F&& f) {
  f("hidden", c.estimator.hidden, kLayerWidth);
  f("learning_rate", c.estimator.learning_rate, kLearningRate);
  f("batch_size", c.estimator.batch_size, Range{1, 1e6});
  f("gamma_start", c.estimator.gamma_start, Range{0, 1, true, true});
  f("gamma_end", c.estimator.gamma_end, Range{0, 1, true, true});
  f("anneal_updates", c.estimator.anneal_updates, Range{0, 1e9});
  f("target_update_interval", c.estimator.target_update_interval, Range{1, 1e9});
  f("max_grad_norm", c.estimator.max_grad_norm, kNonNegative);
  f("boundary_fraction", c.estimator.boundary_fraction, kProbability);
  f("double_q", c.estimator.double_q);
  f("action_factors", c.estimator.action_factors, Range{2, 1e6});
  f("condition_on_last_factor", c.estimator.condition_on_last_factor);
  f("concurrent", c.concurrent);
  f("expectile", c.estimator.expectile, Range{0, 1, true, true});
  f("clamp_bootstrap", c.estimator.clamp_bootstrap);
  f("hard_fraction", c.estimator.hard_fraction, kProbability);
  f("operating_fraction", c.estimator.operating_fraction, kProbability);
  f("finishing_fraction", c.estimator.finishing_fraction, kProbability);
  f("ensemble", c.estimator.ensemble, Range{1, 64});
  f("pretrain_updates", c.pretrain_updates, Range{0, 1e9});
  f("updates_per_collect", c.updates_per_collect, Range{0, 1e7});
  f("threshold", c.threshold, Range{-1e6, 1e6});
}

template <class Feasibility, class F>
void datasetFields(Feasibility& c, F&& f) {
  f("save_dataset", c.save_dataset);
  f("prior_dataset", c.prior_dataset);
}

template <class Config, class F>
void evaluationFields(Config& c, F&& f) {
  f("episodes", c.eval_episodes, Range{1, 1e8});
  f("setup", c.eval_setup);
  f("every", c.eval_every, kCount);
  f("final_episodes", c.final_eval_episodes, Range{1, 1e8});
  f("envs", c.eval_envs, kEnvironments);
  f("setup_episodes", c.setup_eval_episodes, Range{0, 1e8});
  f("success_target", c.success_target, kProbability);
  f("stop_at_target", c.stop_at_target);
  f("keep_best", c.keep_best);
  f("deterministic", c.eval_deterministic);
}

// The top level after `method` (an enum, read by name before these); stages,
// scripted and the sections follow them.
template <class Config, class F>
void topFields(Config& c, F&& f) {
  f("env", c.env);
  f("tree", c.tree);
  f("algorithm", c.algorithm);
  f("seed", c.seed);
  f("num_envs", c.num_envs, kEnvironments);
  f("rollout_steps", c.rollout_steps, Range{1, 1e6});
  f("penalty", c.penalty, Range{0, 1e9});
}

// A field the resolved config leaves out while it is empty (a stage's node and rehearse).
struct OmitIfEmpty {};

// One stage before its reward_scales (a map of the environment's terms).
template <class Stage, class F>
void stageFields(Stage& s, F&& f) {
  f("controller", s.controller);
  f("setup", s.setup);
  f("under_tree", s.under_tree);
  f("steps", s.steps, kCount);
  f("reward", s.reward);
  f("node", s.node, OmitIfEmpty{});
  f("rehearse", s.rehearse, OmitIfEmpty{});
}

// The parser's and the emitter's use of a field list.
auto readInto(MapReader& reader) {
  return [&reader](const char* key, auto& value, const auto&... extra) {
    if constexpr ((std::is_same_v<std::decay_t<decltype(extra)>, Range> && ...))
      reader.get(key, value, extra...);
    else
      reader.get(key, value);
  };
}
auto writeTo(YAML::Emitter& out) {
  return [&out](const char* key, const auto& value, const auto&... extra) {
    if constexpr ((std::is_same_v<std::decay_t<decltype(extra)>, OmitIfEmpty> || ...)) {
      if (value.empty()) return;
    }
    out << YAML::Key << key << YAML::Value;
    if constexpr (requires { value.begin(); } && !std::is_same_v<std::decay_t<decltype(value)>, std::string>) out << YAML::Flow;
    out << value;
  };
}

// The two uses above, for an algorithm's field list.
class ReadFields final : public learner::SettingsFields {
 public:
  explicit ReadFields(MapReader& reader) : reader_(reader) {}
  void field(const char* key, float& v, Range range) override { reader_.get(key, v, range); }
  void field(const char* key, int& v, Range range) override { reader_.get(key, v, range); }
  void field(const char* key, std::vector<int>& v, Range range) override { reader_.get(key, v, range); }
  void field(const char* key, bool& v) override { reader_.get(key, v); }
  void field(const char* key, std::string& v) override { reader_.get(key, v); }

 private:
  MapReader& reader_;
};

class WriteFields final : public learner::SettingsFields {
 public:
  explicit WriteFields(YAML::Emitter& out) : write_(writeTo(out)) {}
  void field(const char* key, float& v, Range) override { write_(key, v); }
  void field(const char* key, int& v, Range) override { write_(key, v); }
  void field(const char* key, std::vector<int>& v, Range) override { write_(key, v); }
  void field(const char* key, bool& v) override { write_(key, v); }
  void field(const char* key, std::string& v) override { write_(key, v); }

 private:
  decltype(writeTo(std::declval<YAML::Emitter&>())) write_;
};

}  // namespace

TrainConfig parseTrainConfig(const std::string& yaml_text, const std::string& source, const std::vector<std::string>& overrides) {
  if (const int line = firstNonTextLine(yaml_text)) {
    throw std::runtime_error(source + ":" + std::to_string(line) +
                             ": not printable UTF-8 text (YAML files are UTF-8, without control characters)");
  }
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(source + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  Overrides set;
  for (const auto& o : overrides) set.keys.push_back(applyOverride(root, o, source));
  requirePrintableScalars(root, source);
  TrainConfig c;
  c.source = source;
  MapReader r(root, "", source, &set);
  std::string method = toString(c.method);
  r.get("method", method);
  c.method = methodFrom(method, source);
  topFields(c, readInto(r));
  try {
    learner::algorithm(c.algorithm);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(source + ": " + e.what());
  }

  const YAML::Node stages = r.raw("stages");
  if (!stages || !stages.IsSequence() || stages.size() == 0) {
    throw std::runtime_error(source + ": stages must be a non-empty list of {controller, setup, under_tree, steps}");
  }
  for (std::size_t i = 0; i < stages.size(); ++i) {
    MapReader s(stages[i], "stages[" + std::to_string(i) + "]", source, &set);
    StageConfig stage;
    stageFields(stage, readInto(s));
    if (const YAML::Node scales = s.raw("reward_scales"); scales && !scales.IsNull()) {
      MapReader per_term(scales, "stages[" + std::to_string(i) + "].reward_scales", source, &set);  // each term once
      for (const auto& kv : scales) {
        const std::string term = kv.first.as<std::string>();
        double scale = 1;
        per_term.get(term.c_str(), scale, Range{0, 100});
        stage.reward_scales[term] = scale;
      }
    }
    s.finish();
    const std::string where = source + ": stages[" + std::to_string(i) + "]";
    if (stage.controller.empty()) throw std::runtime_error(where + ".controller is missing");
    for (const auto& node : stage.rehearse) {
      if (stage.under_tree) throw std::runtime_error(where + ".rehearse needs a flat set-up (under_tree: false)");
      if (!rehearsedStage(c.stages, stage, node) || node == stage.node) {
        throw std::runtime_error(where + ".rehearse: '" + node + "' is not the node of an earlier flat stage of controller '" +
                                 stage.controller + "'");
      }
    }
    if (stage.reward.empty()) stage.reward = stage.controller;
    c.stages.push_back(stage);
  }

  if (const YAML::Node scripted = r.raw("scripted")) {
    if (!scripted.IsMap()) throw std::runtime_error(source + ": scripted must map controller IDs to action indices");
    for (const auto& kv : scripted) {
      if (!kv.first.IsScalar()) throw std::runtime_error(source + ": scripted has a key that is not a controller ID");
      const std::string id = kv.first.as<std::string>();
      try {
        c.scripted[id] = kv.second.as<int>();
      } catch (const YAML::Exception&) {
        throw std::runtime_error(source + ": scripted." + id + " must be an action index");
      }
      if (c.scripted[id] < 0) throw std::runtime_error(source + ": scripted." + id + " must be an action index >= 0");
    }
  }

  for (const std::string& name : c.algorithm_settings.names()) {
    MapReader section = r.child(name.c_str());
    learner::AlgorithmSettings& settings = c.algorithm_settings.of(name);
    ReadFields read(section);
    settings.fields(read);
    section.finish();
    if (const std::string error = settings.error(); !error.empty()) throw std::runtime_error(source + ": " + name + "." + error);
  }

  MapReader f = r.child("feasibility");
  feasibilityFields(c.feasibility, readInto(f));
  if (const YAML::Node nodes = f.raw("node_thresholds"); nodes && !nodes.IsNull()) {
    MapReader per_node(nodes, "feasibility.node_thresholds", f.source(), f.overrides());  // a map, each node once
    for (const auto& kv : nodes) {
      const std::string node = kv.first.as<std::string>();
      float value = 0;
      per_node.get(node.c_str(), value, Range{-1e6, 1e6});
      c.feasibility.node_thresholds[node] = value;
    }
  }
  datasetFields(c.feasibility, readInto(f));
  f.finish();
  if (!(c.feasibility.estimator.gamma_start > 0 && c.feasibility.estimator.gamma_end < 1 &&
        c.feasibility.estimator.gamma_start <= c.feasibility.estimator.gamma_end)) {
    throw std::runtime_error(source + ": feasibility.gamma_start and gamma_end must satisfy 0 < start <= end < 1");
  }
  if (const std::string error = rl::feasibilityConfigError(c.feasibility.estimator); !error.empty()) {
    throw std::runtime_error(source + ": feasibility." + error);
  }

  MapReader e = r.child("evaluation");
  evaluationFields(c, readInto(e));
  e.finish();
  requirePositive(e, "episodes", c.eval_episodes);
  requirePositive(e, "every", c.eval_every);
  requirePositive(e, "final_episodes", c.final_eval_episodes);
  requirePositive(e, "envs", c.eval_envs);
  if (c.setup_eval_episodes < 0) throw std::runtime_error(source + ": evaluation.setup_episodes must be >= 0");
  r.finish();
  if (c.tree.empty() && c.method != Method::Standard) throw std::runtime_error(source + ": tree is missing");
  return c;
}

std::string stageName(const TrainConfig& config, std::size_t stage) {
  auto baseName = [&](const StageConfig& sc) {
    int stages_of = 0;
    for (const auto& s : config.stages) stages_of += s.controller == sc.controller;
    return stages_of > 1 ? sc.controller + "/" + (sc.node.empty() ? sc.setup : sc.node) : sc.controller;
  };
  // Stages that would share a name (a reward schedule in two stages of one set-up)
  // are told apart by their ordinal: summaries are keyed by the name.
  const std::string name = baseName(config.stages.at(stage));
  int same_before = 0;
  for (std::size_t i = 0; i < stage; ++i) same_before += baseName(config.stages[i]) == name;
  return same_before > 0 ? name + "#" + std::to_string(same_before + 1) : name;
}

const StageConfig* rehearsedStage(std::span<const StageConfig> earlier, const StageConfig& stage, const std::string& node) {
  for (const auto& e : earlier) {
    if (e.controller == stage.controller && !e.under_tree && e.node == node) return &e;
  }
  return nullptr;
}

TrainConfig loadTrainConfig(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  constexpr std::uintmax_t kMaxBytes = 1 << 20;  // a config is a few KB: a huge or endless file is refused
  return parseTrainConfig(io::readRegularFile(path, kMaxBytes, "a config"), path.string(), overrides);
}

std::string toYaml(const TrainConfig& c) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "method" << YAML::Value << toString(c.method);
  topFields(c, writeTo(out));
  out << YAML::Key << "stages" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : c.stages) {
    out << YAML::BeginMap;
    stageFields(s, writeTo(out));
    if (!s.reward_scales.empty()) {
      out << YAML::Key << "reward_scales" << YAML::Value << YAML::Flow << YAML::BeginMap;
      for (const auto& [term, scale] : s.reward_scales) out << YAML::Key << term << YAML::Value << scale;
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  if (!c.scripted.empty()) {
    out << YAML::Key << "scripted" << YAML::Value << YAML::BeginMap;
    for (const auto& [id, action] : c.scripted) out << YAML::Key << id << YAML::Value << action;
    out << YAML::EndMap;
  }
  for (const std::string& name : c.algorithm_settings.names()) {
    out << YAML::Key << name << YAML::Value << YAML::BeginMap;
    WriteFields write(out);
    c.algorithm_settings.of(name).clone()->fields(write);  // a copy: fields() hands out its members
    out << YAML::EndMap;
  }
  out << YAML::Key << "feasibility" << YAML::Value << YAML::BeginMap;
  const auto& f = c.feasibility;
  feasibilityFields(f, writeTo(out));
  if (!f.node_thresholds.empty()) {
    out << YAML::Key << "node_thresholds" << YAML::Value << YAML::BeginMap;
    for (const auto& [node, value] : f.node_thresholds) out << YAML::Key << node << YAML::Value << value;
    out << YAML::EndMap;
  }
  datasetFields(f, writeTo(out));
  out << YAML::EndMap << YAML::Key << "evaluation" << YAML::Value << YAML::BeginMap;
  evaluationFields(c, writeTo(out));
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace cbtrl::training
