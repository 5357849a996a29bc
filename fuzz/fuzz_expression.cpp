// The condition-expression parser (_successIf / _failureIf) on arbitrary text:
// a program, or an ExpressionError. A parsed program prints in a form that parses
// back to the same program, and evaluates without reading past its stack.
#include <map>
#include <vector>

#include "cbtrl/bt/errors.h"
#include "cbtrl/bt/expression.h"
#include "cbtrl/bt/status.h"
#include "fuzz_target.h"

using cbtrl::bt::Expression;

namespace {

// Interns identifiers as a tree does: at most 64 distinct conditions.
struct Names {
  std::map<std::string, int, std::less<>> index;
  std::vector<std::string> names;
  int operator()(std::string_view id) {
    if (const auto it = index.find(id); it != index.end()) return it->second;
    if (static_cast<int>(names.size()) == cbtrl::bt::kMaxConditions) throw cbtrl::bt::ExpressionError(0, "too many conditions");
    names.emplace_back(id);
    return index[names.back()] = static_cast<int>(names.size()) - 1;
  }
};

bool sameProgram(const Expression& a, const Expression& b) {
  if (a.program().size() != b.program().size()) return false;
  for (std::size_t i = 0; i < a.program().size(); ++i) {
    if (a.program()[i].kind != b.program()[i].kind || a.program()[i].var != b.program()[i].var) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Names names;
  Expression e;
  try {
    e = Expression::parse(text, [&](std::string_view id) { return names(id); });
  } catch (const cbtrl::bt::ExpressionError& error) {
    cbtrl::fuzz::requireNamed(error, "column ");
    return 0;
  }
  const std::string printed = e.toString(names.names);
  Expression again;
  try {
    again = Expression::parse(printed, [&](std::string_view id) { return names(id); });
  } catch (const cbtrl::bt::ExpressionError& error) {
    cbtrl::fuzz::fail("the printed form '" + printed + "' does not parse: " + error.what());
  }
  if (!sameProgram(e, again)) cbtrl::fuzz::fail("'" + printed + "' parses to another program");
  for (const cbtrl::bt::Valuation v : {0ULL, ~0ULL, 0x0123456789abcdefULL}) {
    if (e.evaluate(v) != again.evaluate(v)) cbtrl::fuzz::fail("'" + printed + "' evaluates differently");
  }
  return 0;
}
