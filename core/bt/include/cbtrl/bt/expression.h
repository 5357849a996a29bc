#pragma once
// Boolean expressions over condition IDs, as written in BehaviorTree.CPP's
// `_successIf` / `_failureIf` attributes: identifiers, `true`, `false`, `!`, `&&`,
// `||` and parentheses, with C precedence (! over && over ||).

#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cbtrl/bt/status.h"

namespace cbtrl::bt {

/// A compiled expression: a postfix program over condition indices.
class Expression {
 public:
  struct Op {
    enum class Kind : std::uint8_t { Var, True, False, Not, And, Or };
    Kind kind;
    int var = -1;  ///< condition index, for Var
  };

  /// Maps an identifier to its condition index (interning it if new).
  using Interner = std::function<int(std::string_view)>;

  Expression() = default;

  /// Parses `text`; throws ExpressionError naming the column of the first error.
  static Expression parse(std::string_view text, const Interner& intern);

  bool empty() const { return program_.empty(); }
  bool evaluate(Valuation valuation) const;
  std::span<const Op> program() const { return program_; }

  /// Evaluates the program over any value type with the given operations; the
  /// analysis uses this to turn an expression into a boolean function.
  template <class V, class VarFn, class NotFn, class AndFn, class OrFn>
  V fold(V truth, V falsity, VarFn var, NotFn negate, AndFn conj, OrFn disj) const;

  /// Source form using the given condition names, parenthesised only where
  /// needed: it parses back to the same program.
  std::string toString(std::span<const std::string> names) const;

 private:
  std::vector<Op> program_;
};

template <class V, class VarFn, class NotFn, class AndFn, class OrFn>
V Expression::fold(V truth, V falsity, VarFn var, NotFn negate, AndFn conj, OrFn disj) const {
  std::vector<V> stack;
  stack.reserve(program_.size());
  for (const Op& op : program_) {
    switch (op.kind) {
      case Op::Kind::Var:
        stack.push_back(var(op.var));
        break;
      case Op::Kind::True:
        stack.push_back(truth);
        break;
      case Op::Kind::False:
        stack.push_back(falsity);
        break;
      case Op::Kind::Not:
        stack.back() = negate(stack.back());
        break;
      case Op::Kind::And:
      case Op::Kind::Or: {
        V rhs = std::move(stack.back());
        stack.pop_back();
        stack.back() = op.kind == Op::Kind::And ? conj(stack.back(), rhs) : disj(stack.back(), rhs);
        break;
      }
    }
  }
  return std::move(stack.back());
}

}  // namespace cbtrl::bt
