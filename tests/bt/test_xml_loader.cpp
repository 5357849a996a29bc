#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cbtrl/btxml/xml_loader.h"

using namespace cbtrl;
using bt::NodeKind;
using bt::TreeError;

namespace {

bt::Tree load(const std::string& xml, const btxml::LoadOptions& options = {}) {
  return btxml::loadTreeString(xml, "test.xml", options);
}

// Loads and returns the TreeError, failing the test if there is none.
TreeError errorOf(const std::string& xml, const btxml::LoadOptions& options = {}) {
  try {
    load(xml, options);
  } catch (const TreeError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a TreeError for:\n" << xml;
  return TreeError({}, "", "");
}

void expectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << text << "' lacks '" << part << "'";
}

}  // namespace

TEST(XmlLoader, LoadsAGroot2StyleTree) {
  const bt::Tree t = load(R"(<?xml version="1.0"?>
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <ReactiveSequence name="Root">
      <ReactiveFallback>
        <Condition ID="Safe"/>
        <Action ID="Safety"/>
      </ReactiveFallback>
      <Action ID="Goal" name="GoToGoal" _successIf="AtGoal" speed="2"/>
    </ReactiveSequence>
  </BehaviorTree>
  <TreeNodesModel><Action ID="Goal"/></TreeNodesModel>
</root>)");
  EXPECT_EQ(t.name(), "Main");
  ASSERT_EQ(t.nodes().size(), 5u);
  EXPECT_EQ(t.node(0).name, "Root");
  EXPECT_EQ(t.node(1).name, "ReactiveFallback");
  EXPECT_EQ(t.node(2).where.line, 6);
  const bt::Node& goal = t.node(t.actions()[1]);
  EXPECT_EQ(goal.name, "GoToGoal");
  EXPECT_EQ(goal.id, "Goal");
  EXPECT_EQ(goal.ports.at("speed"), "2");
  EXPECT_EQ(t.conditions(), (std::vector<std::string>{"Safe", "AtGoal"}));
}

TEST(XmlLoader, ElementsByRegisteredOrDeclaredId) {
  bt::NodeCatalog catalog;
  catalog.registerCondition("Safe");
  btxml::LoadOptions options;
  options.catalog = &catalog;
  const bt::Tree t = load(R"(<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Fallback><Safe/><Escape name="Run"/></Fallback>
  </BehaviorTree>
  <TreeNodesModel><Action ID="Escape"/></TreeNodesModel>
</root>)",
                          options);
  EXPECT_EQ(t.node(1).kind, NodeKind::Condition);
  EXPECT_EQ(t.node(2).kind, NodeKind::Action);
  EXPECT_EQ(t.node(2).id, "Escape");
  EXPECT_EQ(t.node(2).name, "Run");
}

TEST(XmlLoader, SubTreesExpandAndTheMainTreeMayBeChosen) {
  const std::string xml = R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main"><Sequence><SubTree ID="Sub"/><SubTree ID="Sub" _autoremap="true"/></Sequence></BehaviorTree>
  <BehaviorTree ID="Sub"><Action ID="Work"/></BehaviorTree>
</root>)";
  const bt::Tree t = load(xml);
  ASSERT_EQ(t.actions().size(), 2u);
  EXPECT_EQ(t.node(1).kind, NodeKind::SubTree);
  btxml::LoadOptions options;
  options.main_tree = "Sub";
  EXPECT_EQ(load(xml, options).nodes().size(), 1u);
}

TEST(XmlLoader, IncludesResolveRelativeToTheIncludingFile) {
  const auto dir = std::filesystem::temp_directory_path() / "cbtrl_include_test";
  std::filesystem::create_directories(dir / "sub");
  std::ofstream(dir / "main.xml") << R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <include path="sub/part.xml"/>
  <BehaviorTree ID="Main"><SubTree ID="Part"/></BehaviorTree>
</root>)";
  std::ofstream(dir / "sub" / "part.xml") << R"(<root BTCPP_format="4">
  <BehaviorTree ID="Part"><Action ID="A"/></BehaviorTree>
</root>)";
  const bt::Tree t = btxml::loadTreeFile(dir / "main.xml");
  EXPECT_EQ(t.actions().size(), 1u);
  EXPECT_NE(t.node(t.actions()[0]).where.file.find("part.xml"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(XmlLoader, DeclaredProgressionIsRead) {
  const bt::Tree t = load(R"(<root BTCPP_format="4">
  <BehaviorTree ID="Main" _progression="B, A"><Sequence><Action ID="A"/><Action ID="B"/></Sequence></BehaviorTree>
</root>)");
  EXPECT_EQ(t.declaredProgression(), (std::vector<std::string>{"B", "A"}));
}

TEST(XmlLoaderErrors, MalformedXmlNamesFileAndLine) {
  const TreeError e = errorOf("<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n    <Sequence>\n</root>");
  EXPECT_EQ(e.where().file, "test.xml");
  EXPECT_GT(e.where().line, 1);
  expectContains(e.what(), "malformed XML");
}

TEST(XmlLoaderErrors, UnknownNodeIdNamesFileLineAndNode) {
  const TreeError e = errorOf(R"(<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Condition ID="Safe"/>
      <MoveSomewhere/>
    </Sequence>
  </BehaviorTree>
</root>)");
  EXPECT_EQ(e.where().line, 5);
  EXPECT_EQ(e.node(), "MoveSomewhere");
  expectContains(e.what(), "test.xml:5: node 'MoveSomewhere': unknown node ID 'MoveSomewhere'");
}

TEST(XmlLoaderErrors, MissingSubTree) {
  const TreeError e = errorOf(R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <SubTree ID="Nowhere" name="Lost"/>
  </BehaviorTree>
</root>)");
  EXPECT_EQ(e.where().line, 3);
  EXPECT_EQ(e.node(), "Lost");
  expectContains(e.what(), "SubTree 'Nowhere' is not defined (trees: Main)");
}

TEST(XmlLoaderErrors, SubTreeCycle) {
  const TreeError e = errorOf(R"(<root BTCPP_format="4" main_tree_to_execute="A">
  <BehaviorTree ID="A"><SubTree ID="B"/></BehaviorTree>
  <BehaviorTree ID="B"><Sequence><Action ID="X"/><SubTree ID="A"/></Sequence></BehaviorTree>
</root>)");
  EXPECT_EQ(e.where().line, 3);
  expectContains(e.what(), "SubTree cycle: A -> B -> A");
}

TEST(XmlLoaderErrors, WrongNumberOfChildren) {
  TreeError e = errorOf(R"(<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Inverter name="Twice">
        <Condition ID="A"/>
        <Condition ID="B"/>
      </Inverter>
    </Sequence>
  </BehaviorTree>
</root>)");
  EXPECT_EQ(e.where().line, 4);
  EXPECT_EQ(e.node(), "Twice");
  expectContains(e.what(), "Inverter takes exactly 1 child, got 2");

  e = errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="Main">
  <Fallback name="Empty"/>
</BehaviorTree></root>)");
  EXPECT_EQ(e.where().line, 2);
  expectContains(e.what(), "Fallback takes at least 1 children, got 0");

  e = errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="Main">
  <Action ID="Act"><Condition ID="C"/></Action>
</BehaviorTree></root>)");
  expectContains(e.what(), "node 'Act': Action takes exactly 0 children, got 1");

  e = errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="Main"/></root>)");
  expectContains(e.what(), "exactly one root node");
}

TEST(XmlLoaderErrors, VersionsIdsAndAttributes) {
  expectContains(errorOf(R"(<root BTCPP_format="3"><BehaviorTree ID="M"><Action ID="A"/></BehaviorTree></root>)").what(),
                 "BTCPP_format=\"3\" is not supported");
  expectContains(errorOf(R"(<tree><BehaviorTree ID="M"><Action ID="A"/></BehaviorTree></tree>)").what(),
                 "top element must be <root");
  expectContains(errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Action/></BehaviorTree></root>)").what(),
                 "<Action> needs an ID");
  expectContains(
      errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Parallel><Action ID="A"/></Parallel></BehaviorTree></root>)")
          .what(),
      "<Parallel> is not supported");
  expectContains(
      errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="M"><Action ID="A" _skipIf="B"/></BehaviorTree></root>)").what(),
      "_skipIf is not supported");
  const TreeError bad = errorOf(R"(<root BTCPP_format="4"><BehaviorTree ID="M">
  <Action ID="Goal" _successIf="AtGoal &amp;&amp; (Safe"/></BehaviorTree></root>)");
  EXPECT_EQ(bad.where().line, 2);
  expectContains(bad.what(), "node 'Goal': _successIf=\"AtGoal && (Safe\": column 16: expected ')'");
  expectContains(
      errorOf(
          R"(<root BTCPP_format="4"><BehaviorTree ID="A"><Action ID="X"/></BehaviorTree><BehaviorTree ID="B"><Action ID="Y"/></BehaviorTree></root>)")
          .what(),
      "say which one is the main tree");
  expectContains(
      errorOf(R"(<root BTCPP_format="4" main_tree_to_execute="C"><BehaviorTree ID="A"><Action ID="X"/></BehaviorTree></root>)")
          .what(),
      "'C' is not a <BehaviorTree>");
  expectContains(
      errorOf(
          R"(<root BTCPP_format="4"><BehaviorTree ID="A"><Action ID="X"/></BehaviorTree><BehaviorTree ID="A"><Action ID="X"/></BehaviorTree></root>)")
          .what(),
      "defined twice");
  expectContains(
      errorOf(
          R"(<root BTCPP_format="4"><BehaviorTree ID="A"><Condition ID="Go"/></BehaviorTree><TreeNodesModel><Action ID="Go"/></TreeNodesModel></root>)")
          .what(),
      "used as Condition but registered as Action");
}

TEST(XmlLoaderErrors, UnreadableFile) {
  try {
    btxml::loadTreeFile("/nonexistent/tree.xml");
    FAIL();
  } catch (const TreeError& e) {
    expectContains(e.what(), "/nonexistent/tree.xml");
  }
  // A device is never read (it would never end); an include of one is named with its line.
  try {
    btxml::loadTreeFile("/dev/zero");
    FAIL();
  } catch (const TreeError& e) {
    expectContains(e.what(), "/dev/zero: not a regular file (a tree)");
  }
  try {
    btxml::loadTreeString("<root BTCPP_format=\"4\">\n<include path=\"/dev/zero\"/>\n</root>", "main.xml");
    FAIL();
  } catch (const TreeError& e) {
    expectContains(e.what(), "main.xml:2");
    expectContains(e.what(), "/dev/zero: not a regular file (a tree)");
  }
}

TEST(XmlLoaderErrors, DeepNestingIsAnErrorNotACrash) {
  std::string xml = R"(<root BTCPP_format="4"><BehaviorTree ID="M">)";
  for (int i = 0; i < 300; ++i) xml += "<Inverter>";
  xml += R"(<Action ID="A"/>)";
  for (int i = 0; i < 300; ++i) xml += "</Inverter>";
  xml += "</BehaviorTree></root>";
  EXPECT_THROW(load(xml), TreeError);
}

TEST(XmlLoaderErrors, ExponentialSubTreeExpansionIsBounded) {
  // Each level uses the next twice: 2^40 nodes if expanded naively.
  std::string xml = R"(<root BTCPP_format="4" main_tree_to_execute="T0">)";
  for (int i = 0; i < 40; ++i) {
    xml += "<BehaviorTree ID=\"T" + std::to_string(i) + "\"><Sequence><SubTree ID=\"T" + std::to_string(i + 1) +
           "\"/><SubTree ID=\"T" + std::to_string(i + 1) + "\"/></Sequence></BehaviorTree>";
  }
  xml += R"(<BehaviorTree ID="T40"><Action ID="A"/></BehaviorTree></root>)";
  try {
    load(xml);
    FAIL();
  } catch (const TreeError& e) {
    expectContains(e.what(), "more than 100000 nodes");
  }
}
