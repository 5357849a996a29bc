#pragma once
// The node kinds of a tree and what each one is.

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "cbtrl/bt/errors.h"
#include "cbtrl/bt/expression.h"

namespace cbtrl::bt {

enum class NodeKind : std::uint8_t {
  Sequence,          ///< BT.CPP <Sequence>; memory-less here (see docs/bt.md)
  Fallback,          ///< BT.CPP <Fallback>; memory-less here
  ReactiveSequence,  ///< ticks every child from the first at every tick
  ReactiveFallback,
  Inverter,      ///< Success <-> Failure, Running stays
  ForceSuccess,  ///< Failure -> Success
  ForceFailure,  ///< Success -> Failure
  AlwaysSuccess,
  AlwaysFailure,
  Condition,  ///< a boolean of the state: Success or Failure
  Action,     ///< a controller: Running unless its expressions say otherwise
  SubTree,    ///< transparent wrapper around another <BehaviorTree>
};

/// The BT.CPP element name of a kind ("ReactiveSequence", "Action", ...).
std::string_view toString(NodeKind kind);

/// How many children a node of this kind takes.
struct Arity {
  int min;
  int max;  ///< -1: unbounded
};
Arity arityOf(NodeKind kind);

bool isControl(NodeKind kind);    ///< Sequence/Fallback and their reactive forms
bool isDecorator(NodeKind kind);  ///< exactly one child
bool isSequence(NodeKind kind);   ///< Sequence or ReactiveSequence
bool isFallback(NodeKind kind);   ///< Fallback or ReactiveFallback

struct Node {
  NodeKind kind = NodeKind::Sequence;
  std::string name;  ///< `name` attribute, else the ID, else the kind
  std::string id;    ///< condition ID, controller ID or subtree ID; empty otherwise
  std::vector<int> children;
  int condition = -1;                                     ///< Condition: index into Tree::conditions()
  int action = -1;                                        ///< Action: index into Tree::actions()
  Expression success_if;                                  ///< BT.CPP `_successIf`: checked after `_failureIf`
  Expression failure_if;                                  ///< BT.CPP `_failureIf`: checked first
  std::map<std::string, std::string, std::less<>> ports;  ///< other attributes, kept for controllers
  SourceLocation where;
};

}  // namespace cbtrl::bt
