#include "cbtrl/btxml/xml_loader.h"

#include <tinyxml2.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <vector>

#include "cbtrl/io/bounded_file.h"

namespace cbtrl::btxml {

namespace {

using bt::NodeKind;
using bt::SourceLocation;
using bt::TreeError;

constexpr int kMaxDepth = 256;      // element nesting, SubTrees expanded
constexpr int kMaxNodes = 100'000;  // a SubTree used twice per level doubles the tree
constexpr int kMaxIncludeDepth = 32;

// BT.CPP v4 nodes that exist but whose semantics (memory, time, blackboard
// scripts, parallelism) the memory-less theory does not cover.
const std::set<std::string, std::less<>> kUnsupportedBtcppNodes = {"SequenceWithMemory",
                                                                   "Parallel",
                                                                   "ParallelAll",
                                                                   "IfThenElse",
                                                                   "WhileDoElse",
                                                                   "Switch2",
                                                                   "Switch3",
                                                                   "Switch4",
                                                                   "Switch5",
                                                                   "Switch6",
                                                                   "ReactiveSwitch",
                                                                   "Repeat",
                                                                   "RetryUntilSuccessful",
                                                                   "Timeout",
                                                                   "Delay",
                                                                   "KeepRunningUntilFailure",
                                                                   "RunOnce",
                                                                   "Precondition",
                                                                   "LoopInt",
                                                                   "LoopDouble",
                                                                   "LoopString",
                                                                   "LoopBool",
                                                                   "Script",
                                                                   "ScriptCondition",
                                                                   "SetBlackboard",
                                                                   "UnsetBlackboard",
                                                                   "Sleep",
                                                                   "WasEntryUpdated",
                                                                   "SkipUnlessUpdated",
                                                                   "WaitValueUpdate",
                                                                   "Control",
                                                                   "Decorator",
                                                                   "AlwaysRunning",
                                                                   "EntryUpdated"};

const std::map<std::string, NodeKind, std::less<>> kBuiltins = {
    {"Sequence", NodeKind::Sequence},
    {"Fallback", NodeKind::Fallback},
    {"ReactiveSequence", NodeKind::ReactiveSequence},
    {"ReactiveFallback", NodeKind::ReactiveFallback},
    {"Inverter", NodeKind::Inverter},
    {"ForceSuccess", NodeKind::ForceSuccess},
    {"ForceFailure", NodeKind::ForceFailure},
    {"AlwaysSuccess", NodeKind::AlwaysSuccess},
    {"AlwaysFailure", NodeKind::AlwaysFailure},
};

// Pre/post-condition scripts of BT.CPP that change control flow or write the
// blackboard; accepting them silently would make the analysis wrong.
const std::set<std::string, std::less<>> kUnsupportedScripts = {"_skipIf",    "_while",    "_onSuccess",
                                                                "_onFailure", "_onHalted", "_post"};

struct TreeSource {
  const tinyxml2::XMLElement* element;
  std::string file;
};

class Loader {
 public:
  explicit Loader(const LoadOptions& options) : options_(options) {
    if (options.catalog) catalog_ = *options.catalog;
  }

  bt::Tree load(std::string_view xml, const std::string& source, const std::filesystem::path& base) {
    const tinyxml2::XMLElement* root = parseDocument(xml, source, base, 0);
    std::string main = options_.main_tree;
    if (main.empty()) {
      if (const char* m = root->Attribute("main_tree_to_execute")) main = m;
    }
    if (main.empty()) {
      if (trees_.size() != 1) {
        throw TreeError({source, root->GetLineNum()}, "root",
                        "no main_tree_to_execute and " + std::to_string(trees_.size()) + " <BehaviorTree> elements (" +
                            treeList() + "): say which one is the main tree");
      }
      main = trees_.begin()->first;
    }
    const auto it = trees_.find(main);
    if (it == trees_.end()) {
      throw TreeError({source, root->GetLineNum()}, "root",
                      "main_tree_to_execute '" + main + "' is not a <BehaviorTree> of the file (" + treeList() + ")");
    }

    builder_ = std::make_unique<bt::TreeBuilder>(main, source);
    if (const char* order = it->second.element->Attribute("_progression")) {
      builder_->setDeclaredProgression(splitList(order));
    }
    stack_.push_back(main);
    const int root_node = instantiateTreeBody(it->second, 0);
    stack_.pop_back();
    builder_->setRoot(root_node);
    return std::move(*builder_).build();
  }

 private:
  // Parses one file's text, registering its trees, models and includes.
  const tinyxml2::XMLElement* parseDocument(std::string_view xml, const std::string& source, const std::filesystem::path& base,
                                            int include_depth) {
    auto doc = std::make_unique<tinyxml2::XMLDocument>();
    if (doc->Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
      throw TreeError({source, doc->ErrorLineNum()}, "<xml>", std::string("malformed XML: ") + doc->ErrorStr());
    }
    const tinyxml2::XMLElement* root = doc->RootElement();
    if (!root || std::string_view(root->Name()) != "root") {
      throw TreeError({source, root ? root->GetLineNum() : 1}, root ? root->Name() : "<xml>",
                      "the top element must be <root BTCPP_format=\"4\">");
    }
    if (const char* format = root->Attribute("BTCPP_format"); format && std::string_view(format) != "4") {
      throw TreeError({source, root->GetLineNum()}, "root",
                      std::string("BTCPP_format=\"") + format + "\" is not supported; cbtrl reads BTCPP_format=\"4\"");
    }
    for (const auto* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string_view tag = e->Name();
      if (tag == "BehaviorTree") {
        const char* id = e->Attribute("ID");
        if (!id || !*id) throw TreeError({source, e->GetLineNum()}, "BehaviorTree", "<BehaviorTree> needs an ID");
        if (trees_.count(id)) {
          throw TreeError({source, e->GetLineNum()}, id,
                          std::string("<BehaviorTree ID=\"") + id + "\"> is defined twice (first in " + trees_.at(id).file + ":" +
                              std::to_string(trees_.at(id).element->GetLineNum()) + ")");
        }
        trees_.emplace(id, TreeSource{e, source});
      } else if (tag == "TreeNodesModel") {
        readModel(e, source);
      } else if (tag == "include") {
        readInclude(e, source, base, include_depth);
      } else {
        throw TreeError({source, e->GetLineNum()}, std::string(tag),
                        "unexpected element <" + std::string(tag) +
                            "> under <root> (expected <BehaviorTree>, <TreeNodesModel> or <include>)");
      }
    }
    documents_.push_back(std::move(doc));
    return root;
  }

  void readModel(const tinyxml2::XMLElement* model, const std::string& source) {
    for (const auto* e = model->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string_view tag = e->Name();
      if (tag != "Condition" && tag != "Action") continue;  // Control/Decorator/SubTree models: nothing to do
      const char* id = e->Attribute("ID");
      if (!id || !*id) throw TreeError({source, e->GetLineNum()}, std::string(tag), "model entry needs an ID");
      const NodeKind kind = tag == "Condition" ? NodeKind::Condition : NodeKind::Action;
      if (const auto known = catalog_.kindOf(id); known && *known != kind) {
        throw TreeError({source, e->GetLineNum()}, id,
                        std::string("declared as ") + std::string(bt::toString(kind)) + " but registered as " +
                            std::string(bt::toString(*known)));
      }
      kind == NodeKind::Condition ? catalog_.registerCondition(id) : catalog_.registerAction(id);
    }
  }

  void readInclude(const tinyxml2::XMLElement* e, const std::string& source, const std::filesystem::path& base,
                   int include_depth) {
    const char* path = e->Attribute("path");
    if (!path || !*path) throw TreeError({source, e->GetLineNum()}, "include", "<include> needs a path");
    if (include_depth >= kMaxIncludeDepth) {
      throw TreeError({source, e->GetLineNum()}, "include",
                      "includes nested deeper than " + std::to_string(kMaxIncludeDepth) + " (a cycle?)");
    }
    std::filesystem::path file = path;
    if (file.is_relative()) file = base / file;
    std::string text;
    try {
      text = io::readRegularFile(file, io::kMaxTreeBytes, "a tree");
    } catch (const io::FileError& error) {
      throw TreeError({source, e->GetLineNum()}, "include", "cannot read the include: " + std::string(error.what()));
    }
    parseDocument(text, file.string(), file.parent_path(), include_depth + 1);
  }

  int instantiateTreeBody(const TreeSource& tree, int depth) {
    const tinyxml2::XMLElement* first = tree.element->FirstChildElement();
    const char* id = tree.element->Attribute("ID");
    if (!first || first->NextSiblingElement()) {
      throw TreeError({tree.file, tree.element->GetLineNum()}, id, "a <BehaviorTree> must have exactly one root node");
    }
    return instantiate(first, tree.file, depth);
  }

  int instantiate(const tinyxml2::XMLElement* e, const std::string& file, int depth) {
    const SourceLocation where{file, e->GetLineNum()};
    const std::string tag = e->Name();
    const char* name_attr = e->Attribute("name");
    const std::string name = name_attr ? name_attr : "";
    if (depth > kMaxDepth) throw TreeError(where, tag, "tree nested deeper than " + std::to_string(kMaxDepth));
    if (builder_->nodeCount() >= kMaxNodes) {
      throw TreeError(where, tag, "tree has more than " + std::to_string(kMaxNodes) + " nodes after SubTree expansion");
    }

    NodeKind kind;
    std::string id;
    if (const auto b = kBuiltins.find(tag); b != kBuiltins.end()) {
      kind = b->second;
    } else if (tag == "Condition" || tag == "Action" || tag == "SubTree") {
      kind = tag == "Condition" ? NodeKind::Condition : tag == "Action" ? NodeKind::Action : NodeKind::SubTree;
      const char* id_attr = e->Attribute("ID");
      if (!id_attr || !*id_attr) throw TreeError(where, name.empty() ? tag : name, "<" + tag + "> needs an ID");
      id = id_attr;
      if (kind != NodeKind::SubTree) {
        if (const auto known = catalog_.kindOf(id); known && *known != kind) {
          throw TreeError(where, id, "used as " + tag + " but registered as " + std::string(bt::toString(*known)));
        }
      }
    } else if (const auto registered = catalog_.kindOf(tag)) {
      kind = *registered;
      id = tag;
    } else if (kUnsupportedBtcppNodes.count(tag)) {
      throw TreeError(where, name.empty() ? tag : name,
                      "BehaviorTree.CPP node <" + tag +
                          "> is not supported: its memory or timing is outside the memory-less convergence theory");
    } else {
      throw TreeError(where, name.empty() ? tag : name,
                      "unknown node ID '" + tag + "': register it, declare it in <TreeNodesModel>, or write <Condition ID=\"" +
                          tag + "\"/> or <Action ID=\"" + tag + "\"/>");
    }

    const int node = builder_->add(kind, id, name, where);
    readAttributes(e, node, kind, where);

    if (kind == NodeKind::SubTree) {
      if (e->FirstChildElement()) throw TreeError(where, builder_->node(node).name, "<SubTree> takes no children");
      const auto sub = trees_.find(id);
      if (sub == trees_.end()) {
        throw TreeError(where, builder_->node(node).name, "SubTree '" + id + "' is not defined (trees: " + treeList() + ")");
      }
      if (std::find(stack_.begin(), stack_.end(), id) != stack_.end()) {
        std::string cycle;
        for (const auto& t : stack_) cycle += t + " -> ";
        throw TreeError(where, builder_->node(node).name, "SubTree cycle: " + cycle + id);
      }
      stack_.push_back(id);
      builder_->addChild(node, instantiateTreeBody(sub->second, depth + 1));
      stack_.pop_back();
      return node;
    }
    for (const auto* child = e->FirstChildElement(); child; child = child->NextSiblingElement()) {
      builder_->addChild(node, instantiate(child, file, depth + 1));
    }
    return node;
  }

  void readAttributes(const tinyxml2::XMLElement* e, int node, NodeKind kind, const SourceLocation& where) {
    for (const auto* a = e->FirstAttribute(); a; a = a->Next()) {
      const std::string_view key = a->Name();
      if (key == "name" || key == "ID") continue;
      if (key == "_successIf") {
        builder_->setSuccessIf(node, a->Value());
      } else if (key == "_failureIf") {
        builder_->setFailureIf(node, a->Value());
      } else if (kUnsupportedScripts.count(key)) {
        throw TreeError(where, builder_->node(node).name,
                        "attribute " + std::string(key) + " is not supported (only _successIf and _failureIf)");
      } else if (key == "_autoremap" && kind == NodeKind::SubTree) {
        continue;  // blackboard remapping: no blackboard here
      } else {
        builder_->setPort(node, std::string(key), a->Value());
      }
    }
  }

  std::string treeList() const {
    std::string out;
    for (const auto& [id, source] : trees_) out += (out.empty() ? "" : ", ") + id;
    return out.empty() ? "none" : out;
  }

  static std::vector<std::string> splitList(std::string_view text) {
    std::vector<std::string> out;
    std::string item;
    auto flush = [&] {
      const auto first = item.find_first_not_of(" \t\n");
      const auto last = item.find_last_not_of(" \t\n");
      if (first != std::string::npos) out.push_back(item.substr(first, last - first + 1));
      item.clear();
    };
    for (const char c : text) {
      if (c == ',' || c == ';') {
        flush();
      } else {
        item += c;
      }
    }
    flush();
    return out;
  }

  const LoadOptions& options_;
  bt::NodeCatalog catalog_;
  std::vector<std::unique_ptr<tinyxml2::XMLDocument>> documents_;
  std::map<std::string, TreeSource, std::less<>> trees_;
  std::vector<std::string> stack_;  // SubTree IDs being expanded
  std::unique_ptr<bt::TreeBuilder> builder_;
};

}  // namespace

bt::Tree loadTreeFile(const std::filesystem::path& path, const LoadOptions& options) {
  std::string text;
  try {
    text = io::readRegularFile(path, io::kMaxTreeBytes, "a tree");
  } catch (const io::FileError& error) {
    throw TreeError({path.string(), 0}, "<file>", error.what());
  }
  return Loader(options).load(text, path.string(), path.parent_path());
}

bt::Tree loadTreeString(std::string_view xml, const std::string& source_name, const LoadOptions& options,
                        const std::filesystem::path& base_directory) {
  return Loader(options).load(xml, source_name, base_directory);
}

}  // namespace cbtrl::btxml
