#include <gtest/gtest.h>

#include <map>
#include <string>

#include "cbtrl/bt/errors.h"
#include "cbtrl/bt/expression.h"

using cbtrl::bt::Expression;
using cbtrl::bt::ExpressionError;
using cbtrl::bt::Valuation;

namespace {

struct Names {
  std::map<std::string, int> index;
  Expression parse(const std::string& text) {
    return Expression::parse(text, [this](std::string_view id) {
      auto [it, inserted] = index.emplace(std::string(id), static_cast<int>(index.size()));
      return it->second;
    });
  }
};

Valuation bits(std::initializer_list<int> set) {
  Valuation v = 0;
  for (int k : set) v |= Valuation{1} << k;
  return v;
}

}  // namespace

TEST(Expression, IdentifiersAreInternedInOrderOfAppearance) {
  Names n;
  n.parse("B && A || B");
  EXPECT_EQ(n.index.at("B"), 0);
  EXPECT_EQ(n.index.at("A"), 1);
}

TEST(Expression, NotBindsTighterThanAndTighterThanOr) {
  Names n;
  // a || b && !c  ==  a || (b && (!c))
  const Expression e = n.parse("a || b && !c");
  for (Valuation v = 0; v < 8; ++v) {
    const bool a = v & 1, b = v & 2, c = v & 4;
    EXPECT_EQ(e.evaluate(v), a || (b && !c)) << "valuation " << v;
  }
}

TEST(Expression, ParenthesesOverridePrecedence) {
  Names n;
  const Expression e = n.parse("!(a || b) && c");
  for (Valuation v = 0; v < 8; ++v) {
    const bool a = v & 1, b = v & 2, c = v & 4;
    EXPECT_EQ(e.evaluate(v), !(a || b) && c);
  }
}

TEST(Expression, LiteralsAndDoubleNegation) {
  Names n;
  EXPECT_TRUE(n.parse("true").evaluate(0));
  EXPECT_FALSE(n.parse("false || false").evaluate(0));
  const Expression e = n.parse("!!x");
  EXPECT_TRUE(e.evaluate(bits({0})));
  EXPECT_FALSE(e.evaluate(0));
}

TEST(Expression, ToStringParsesBackToTheSameProgram) {
  Names n;
  const std::vector<std::string> names = {"a", "b", "c"};
  EXPECT_EQ(n.parse("a || b && !c").toString(names), "a || b && !c");
  EXPECT_EQ(n.parse("(a || b) && !(c && a)").toString(names), "(a || b) && !(c && a)");
  EXPECT_EQ(n.parse("a && (b && c)").toString(names), "a && (b && c)") << "a right operand keeps its parentheses";
  EXPECT_EQ(n.parse("((a)) || (b)").toString(names), "a || b");
  // A chain of 300 terms is flat (it once printed 300 levels deep, past the
  // parser's nesting bound of 256).
  std::string chain = "a";
  for (int i = 0; i < 299; ++i) chain += i % 2 ? " || b" : " || c";
  const Expression e = n.parse(chain);
  EXPECT_EQ(e.toString(names), chain);
  const Expression again = n.parse(e.toString(names));
  ASSERT_EQ(again.program().size(), e.program().size());
  for (std::size_t i = 0; i < e.program().size(); ++i) EXPECT_EQ(again.program()[i].kind, e.program()[i].kind);
}

TEST(Expression, ErrorsNameTheColumn) {
  Names n;
  const auto column_of = [&](const std::string& text) {
    try {
      n.parse(text);
    } catch (const ExpressionError& e) {
      return e.column();
    }
    return -1;
  };
  EXPECT_EQ(column_of(""), 1);
  EXPECT_EQ(column_of("a &&"), 5);
  EXPECT_EQ(column_of("a & b"), 3);
  EXPECT_EQ(column_of("(a || b"), 8);
  EXPECT_EQ(column_of("a b"), 3);
  EXPECT_EQ(column_of("x == 1"), 3);
  EXPECT_EQ(column_of("a || 3"), 6);
}

TEST(Expression, HostileNestingIsAnErrorNotACrash) {
  Names n;
  EXPECT_THROW(n.parse(std::string(5000, '!') + "a"), ExpressionError);
  EXPECT_THROW(n.parse(std::string(5000, '(') + "a" + std::string(5000, ')')), ExpressionError);
  // Long flat chains are fine: they do not nest.
  std::string chain = "a";
  for (int i = 0; i < 2000; ++i) chain += " && a";
  EXPECT_TRUE(n.parse(chain).evaluate(bits({0})));
}
