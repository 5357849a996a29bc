// deploy/k8s is a run: its ConfigMap's training config is the repository's
// goal-reach-2d CBTRL config and its tree the repository's tree (a copy that must
// not drift), and every container runs the image with a role the entrypoint knows.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "cbtrl/training/train_config.h"

namespace fs = std::filesystem;

namespace {
const fs::path kSource = CBTRL_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::vector<YAML::Node> documents() {
  std::vector<YAML::Node> all;
  for (const char* f : {"config.yaml", "discovery.yaml", "learner.yaml", "feasibility.yaml", "actors.yaml"}) {
    for (const auto& d : YAML::LoadAll(slurp(kSource / "deploy/k8s" / f))) all.push_back(d);
  }
  return all;
}
}  // namespace

TEST(Manifests, TheConfigMapCarriesTheRepositorysConfigAndTreeUnchanged) {
  YAML::Node map;
  for (const auto& d : documents()) {
    if (d["kind"].as<std::string>() == "ConfigMap") map = d;
  }
  ASSERT_TRUE(map) << "deploy/k8s/config.yaml has no ConfigMap";
  const std::string run = map["data"]["run.yaml"].as<std::string>();
  const auto shipped = cbtrl::training::parseTrainConfig(run, (kSource / "deploy/k8s/config.yaml").string());
  const auto repository = cbtrl::training::loadTrainConfig(kSource / "configs/goal_reach_2d/cbtrl.yaml");
  auto same = shipped;
  same.tree = repository.tree;
  same.source = repository.source;
  EXPECT_EQ(cbtrl::training::toYaml(same), cbtrl::training::toYaml(repository))
      << "deploy/k8s/config.yaml's run.yaml has drifted from configs/goal_reach_2d/cbtrl.yaml";
  EXPECT_EQ(shipped.tree, "goal_reach_2d.xml");
  EXPECT_EQ(map["data"]["goal_reach_2d.xml"].as<std::string>(), slurp(kSource / "trees/goal_reach_2d.xml"));
  EXPECT_EQ(std::stoi(map["data"]["actors"].as<std::string>()), 3);
}

TEST(Manifests, EveryContainerRunsTheImageWithARoleTheEntrypointKnows) {
  const std::set<std::string> roles = {"learner", "feasibility", "actor", "discovery-server"};
  const std::string entrypoint = slurp(kSource / "deploy/container/entrypoint.sh");
  std::set<std::string> seen;
  int actor_replicas = 0;
  for (const auto& d : documents()) {
    const std::string kind = d["kind"].as<std::string>();
    YAML::Node spec;
    if (kind == "Pod") spec = d["spec"];
    if (kind == "Deployment") spec = d["spec"]["template"]["spec"];
    if (!spec) continue;
    for (const auto& c : spec["containers"]) {
      EXPECT_EQ(c["image"].as<std::string>(), "cbtrl:latest");
      const std::string role = c["args"][0].as<std::string>();
      EXPECT_TRUE(roles.count(role)) << role;
      EXPECT_NE(entrypoint.find(role), std::string::npos) << role;
      EXPECT_TRUE(c["resources"]["requests"]["cpu"]) << role << ": resource requests stated";
      seen.insert(role);
      if (role == "actor") actor_replicas = d["spec"]["replicas"].as<int>();
    }
  }
  EXPECT_EQ(seen, roles);
  EXPECT_EQ(actor_replicas, 3) << "the ConfigMap's actors";
}
