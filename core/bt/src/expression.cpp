#include "cbtrl/bt/expression.h"

#include <cctype>

#include "cbtrl/bt/errors.h"

namespace cbtrl::bt {

ExpressionError::ExpressionError(int column, const std::string& message)
    : std::runtime_error("column " + std::to_string(column) + ": " + message), column_(column) {}

namespace {

constexpr int kEvalStack = 512;

// Recursive-descent parser emitting postfix code:
//   or   := and ('||' and)*
//   and  := unary ('&&' unary)*
//   unary:= '!' unary | primary
//   primary := identifier | 'true' | 'false' | '(' or ')'
class Parser {
 public:
  Parser(std::string_view text, const Expression::Interner& intern, std::vector<Expression::Op>& out)
      : text_(text), intern_(intern), out_(out) {}

  void parseAll() {
    skipSpace();
    if (pos_ == text_.size()) fail("empty expression");
    parseOr();
    skipSpace();
    if (pos_ != text_.size()) fail("unexpected '" + std::string(1, text_[pos_]) + "'");
  }

 private:
  using Kind = Expression::Op::Kind;

  [[noreturn]] void fail(const std::string& message) const { throw ExpressionError(static_cast<int>(pos_) + 1, message); }

  void skipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }

  bool accept(std::string_view token) {
    skipSpace();
    if (text_.substr(pos_, token.size()) == token) {
      pos_ += token.size();
      return true;
    }
    return false;
  }

  void parseOr() {
    parseAnd();
    while (accept("||")) {
      parseAnd();
      out_.push_back({Kind::Or});
    }
  }

  void parseAnd() {
    parseUnary();
    while (accept("&&")) {
      parseUnary();
      out_.push_back({Kind::And});
    }
  }

  void parseUnary() {
    // Bounded so that a hostile "!!!!…" or "((((…" cannot exhaust the stack.
    if (++depth_ > kMaxDepth) fail("expression nested deeper than " + std::to_string(kMaxDepth));
    skipSpace();
    if (pos_ < text_.size() && text_[pos_] == '!' && text_.substr(pos_, 2) != "!=") {
      ++pos_;
      parseUnary();
      out_.push_back({Kind::Not});
    } else {
      parsePrimary();
    }
    --depth_;
  }

  void parsePrimary() {
    skipSpace();
    if (pos_ == text_.size()) fail("expected a condition ID, 'true', 'false', '!' or '(' at end of input");
    const char c = text_[pos_];
    if (c == '(') {
      ++pos_;
      parseOr();
      if (!accept(")")) fail("expected ')'");
      return;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t start = pos_;
      while (pos_ < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) {
        ++pos_;
      }
      const std::string_view word = text_.substr(start, pos_ - start);
      if (word == "true") {
        out_.push_back({Kind::True});
      } else if (word == "false") {
        out_.push_back({Kind::False});
      } else {
        out_.push_back({Kind::Var, intern_(word)});
      }
      return;
    }
    fail("unexpected '" + std::string(1, c) + "' (only condition IDs, true, false, !, &&, || and parentheses are allowed)");
  }

  static constexpr int kMaxDepth = 256;
  std::string_view text_;
  const Expression::Interner& intern_;
  std::vector<Expression::Op>& out_;
  std::size_t pos_ = 0;
  int depth_ = 0;
};

}  // namespace

Expression Expression::parse(std::string_view text, const Interner& intern) {
  Expression e;
  Parser(text, intern, e.program_).parseAll();
  // evaluate() uses a fixed stack; the parser's nesting bound keeps us inside it.
  int depth = 0;
  for (const Op& op : e.program_) {
    const bool pushes = op.kind == Op::Kind::Var || op.kind == Op::Kind::True || op.kind == Op::Kind::False;
    const bool pops = op.kind == Op::Kind::And || op.kind == Op::Kind::Or;
    depth += pushes ? 1 : (pops ? -1 : 0);
    if (depth > kEvalStack) throw ExpressionError(1, "expression too deeply nested");
  }
  return e;
}

bool Expression::evaluate(Valuation valuation) const {
  // Postfix evaluation on a small bit stack: depth is bounded by the parser.
  std::uint64_t stack[kEvalStack];
  int top = -1;
  for (const Op& op : program_) {
    switch (op.kind) {
      case Op::Kind::Var:
        stack[++top] = (valuation >> op.var) & 1U;
        break;
      case Op::Kind::True:
        stack[++top] = 1;
        break;
      case Op::Kind::False:
        stack[++top] = 0;
        break;
      case Op::Kind::Not:
        stack[top] ^= 1U;
        break;
      case Op::Kind::And:
        --top;
        stack[top] &= stack[top + 1];
        break;
      case Op::Kind::Or:
        --top;
        stack[top] |= stack[top + 1];
        break;
    }
  }
  return stack[0] != 0;
}

// Parentheses only where the parser needs them, so that the text parses back to
// the same program: a left-leaning chain "a || b || c" prints flat (fully
// parenthesised, 300 terms nested past the parser's depth bound; found by
// fuzz_expression), a right operand of the same operator keeps its parentheses.
std::string Expression::toString(std::span<const std::string> names) const {
  struct Text {
    std::string s;
    int precedence;  // 0 ||, 1 &&, 2 ! and atoms
  };
  const auto wrap = [](const Text& t, bool parenthesise) {
    if (!parenthesise) return t.s;
    std::string out;  // appended, not "(" + s + ")": gcc 12 warns falsely (-Wrestrict) on that
    out.reserve(t.s.size() + 2);
    out += '(';
    out += t.s;
    out += ')';
    return out;
  };
  return fold<Text>(
             {"true", 2}, {"false", 2},
             [&](int v) {
               return Text{names[v], 2};
             },
             [&](const Text& a) {
               return Text{std::string(1, '!').append(wrap(a, a.precedence < 2)), 2};
             },
             [&](const Text& a, const Text& b) {
               return Text{wrap(a, a.precedence < 1) + " && " + wrap(b, b.precedence <= 1), 1};
             },
             [&](const Text& a, const Text& b) {
               return Text{a.s + " || " + wrap(b, b.precedence <= 0), 0};
             })
      .s;
}

}  // namespace cbtrl::bt
