#pragma once
// `cbtrl analyze TREE.xml [--state "A=1,B=0"] [--json] [--progression a,b,c]`.

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace cbtrl::apps {

struct AnalyzeOptions {
  std::string tree_path;
  std::optional<std::string> state;  ///< evaluate at this assignment of the conditions
  bool json = false;
  std::vector<std::string> progression;  ///< overrides the intended order (action names)
  std::string main_tree;                 ///< overrides main_tree_to_execute
};

/// Prints the analysis (or the evaluation at a state) to `out`; errors go to
/// `err`. Returns the process exit code.
int runAnalyze(const AnalyzeOptions& options, std::ostream& out, std::ostream& err);

}  // namespace cbtrl::apps
