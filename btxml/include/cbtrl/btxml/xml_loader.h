#pragma once
// Loads behaviour trees from BehaviorTree.CPP v4 XML, as Groot2 writes them:
//   <root BTCPP_format="4" main_tree_to_execute="Main">
//     <BehaviorTree ID="Main"> ... </BehaviorTree>
//     <TreeNodesModel> <Condition ID="Safe"/> <Action ID="Goal"/> </TreeNodesModel>
//   </root>
// Every error is a bt::TreeError naming the file, the line and the node.

#include <filesystem>
#include <string>
#include <string_view>

#include "cbtrl/bt/node_catalog.h"
#include "cbtrl/bt/tree.h"

namespace cbtrl::btxml {

struct LoadOptions {
  /// Registered IDs, for elements written as `<Safe/>` rather than
  /// `<Condition ID="Safe"/>`; IDs declared in <TreeNodesModel> are added to these.
  const bt::NodeCatalog* catalog = nullptr;
  /// Overrides the file's main_tree_to_execute.
  std::string main_tree;
};

bt::Tree loadTreeFile(const std::filesystem::path& path, const LoadOptions& options = {});

/// `source_name` is what errors call the text; <include path> resolves relative to
/// `base_directory`.
bt::Tree loadTreeString(std::string_view xml, const std::string& source_name = "<string>", const LoadOptions& options = {},
                        const std::filesystem::path& base_directory = std::filesystem::current_path());

}  // namespace cbtrl::btxml
