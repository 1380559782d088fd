// The broker policies as pluginlib plugins, found the way a devel space finds them: the
// test points ROS_PACKAGE_PATH at the source tree (rospack reads fogslam_ros's
// package.xml export -> policy_plugins.xml) and CMAKE_PREFIX_PATH at build/devel
// (pluginlib loads <prefix>/lib/libfogslam_ros_policies.so), as setup.bash does.
#include "fogslam_ros/policy_plugin.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <pluginlib/class_loader.hpp>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"
#include "fogslam_offload/policy.h"
#include "fogslam_ros/policy_loader.h"

#ifndef FOGSLAM_DEVEL_DIR
#error "FOGSLAM_DEVEL_DIR must name the catkin devel space"
#endif

namespace fogslam_ros {
namespace {

class DevelSpace : public ::testing::Environment {
 public:
  void SetUp() override {
    const char* src = std::getenv("FOGSLAM_SOURCE_DIR");
    ASSERT_NE(src, nullptr) << "FOGSLAM_SOURCE_DIR must be set (ctest sets it)";
    setenv("ROS_PACKAGE_PATH", src, 1);
    setenv("CMAKE_PREFIX_PATH", FOGSLAM_DEVEL_DIR, 1);
    unsetenv("AMENT_PREFIX_PATH");
  }
};
const auto* const kDevelSpace = ::testing::AddGlobalTestEnvironment(new DevelSpace);

const std::vector<std::pair<std::string, std::string>> kPlugins = {
    {"fogslam_offload/Ilp", "ilp"},
    {"fogslam_offload/StaticCloud", "static_cloud"},
    {"fogslam_offload/StaticEdge", "static_edge"},
    {"fogslam_offload/StaticRobot", "static_robot"},
};

// docs/offload.md's example instance.
fogslam_offload::Model ExampleModel() {
  return fogslam_offload::BuildModel(
      fogslam_offload::ToOffloadInputs(fogslam_offload::ParsePaperInputs(R"({
        "X": 120, "X_min": 60, "rho": 10,
        "Pr": 0.006, "Pe": 0.002, "Pc": 0.001,
        "Ore": 0.0003, "Oec": 0.002, "Ler": 0.0001, "Lce": 0.0005,
        "Er": 0.03, "Eo": 0.002, "omega": 1.0, "Ethr": 40,
        "Ce": 0.01, "Cc": 0.004, "alpha": 1, "beta": 1.5,
        "Tres": 0.25, "cloud_available": true})")));
}

TEST(PolicyPlugins, PluginlibDeclaresEachByName) {
  pluginlib::ClassLoader<PolicyPlugin> loader("fogslam_ros", "fogslam_ros::PolicyPlugin");
  std::vector<std::string> declared = loader.getDeclaredClasses();
  std::sort(declared.begin(), declared.end());
  std::vector<std::string> expected;
  for (const auto& p : kPlugins) expected.push_back(p.first);
  EXPECT_EQ(declared, expected);
  for (const auto& [lookup, core] : kPlugins) {
    SCOPED_TRACE(lookup);
    pluginlib::UniquePtr<PolicyPlugin> plugin = loader.createUniqueInstance(lookup);
    ASSERT_TRUE(plugin);
    EXPECT_EQ(plugin->Name(), core);
    EXPECT_FALSE(plugin->initialized());
    // Not initialized: using it is a programming error, not a silent default.
    EXPECT_THROW(plugin->Decide(ExampleModel(), nullptr), std::logic_error);
  }
}

TEST(PolicyPlugins, EachDecidesLikeTheCorePolicy) {
  PolicyLoader loader;
  const fogslam_offload::Model model = ExampleModel();
  std::vector<std::vector<int64_t>> splits;
  for (const auto& [lookup, core] : kPlugins) {
    SCOPED_TRACE(lookup);
    std::shared_ptr<PolicyPlugin> plugin = loader.Load(lookup);
    ASSERT_TRUE(plugin->initialized());
    EXPECT_EQ(plugin->lookup_name(), lookup);
    const fogslam_offload::SolveResult got = plugin->Decide(model, nullptr);
    const fogslam_offload::SolveResult want =
        fogslam_offload::CreatePolicy(core)->Decide(model, nullptr);
    EXPECT_EQ(got.status, want.status);
    EXPECT_EQ(got.x, want.x);
    EXPECT_EQ(got.particles, want.particles);
    EXPECT_DOUBLE_EQ(got.objective, want.objective);
    splits.push_back(got.x);
  }
  // The example is one where the four policies place the particles differently.
  ASSERT_EQ(splits.size(), 4u);
  EXPECT_EQ(splits[0], (std::vector<int64_t>{0, 74, 46}));  // ilp, as docs/offload.md shows
  for (size_t a = 0; a < splits.size(); ++a) {
    for (size_t b = a + 1; b < splits.size(); ++b) EXPECT_NE(splits[a], splits[b]) << a << " " << b;
  }
}

TEST(PolicyPlugins, UnknownNameListsTheKnownOnes) {
  PolicyLoader loader;
  try {
    loader.Load("fogslam_offload/Greedy");
    FAIL() << "an unknown policy must not load";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'fogslam_offload/Greedy'"), std::string::npos) << what;
    for (const auto& p : kPlugins) EXPECT_NE(what.find(p.first), std::string::npos) << what;
  }
  // The core registry names are not plugin names.
  EXPECT_THROW(loader.Load("ilp"), std::invalid_argument);
}

TEST(PolicyPlugins, OptionsAreValidatedAndKept) {
  PolicyLoader loader;
  fogslam_offload::SolveOptions bad;
  bad.node_limit = 0;
  try {
    loader.Load("fogslam_offload/Ilp", bad);
    FAIL() << "node_limit 0 must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("node_limit"), std::string::npos) << e.what();
  }
  fogslam_offload::SolveOptions small;
  small.node_limit = 1;
  auto plugin = loader.Load("fogslam_offload/Ilp", small);
  EXPECT_EQ(plugin->options().node_limit, 1);
  // One node cannot prove optimality on the example: the limit reached the solver.
  EXPECT_EQ(plugin->Decide(ExampleModel(), nullptr).status, fogslam_offload::SolveStatus::kLimit);
  EXPECT_THROW(plugin->initialize("again", small), std::logic_error);
}

}  // namespace
}  // namespace fogslam_ros
