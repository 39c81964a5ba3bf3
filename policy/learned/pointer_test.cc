// vrptr's networks and checkpoints. Links torch: labelled "torch", not in the sanitizer build.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "policy/exploration_snapshot.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/pointer_network.h"
#include "policy/learned/pointer_trainer.h"
#include "policy/test_worlds.h"
#include "policy/utility_strategy.h"

namespace vorex {
namespace {

using testing::Robot;

constexpr int64_t K = 8, F = kCandidateFeatures, G = kRobotFeatures, H = 32;

std::filesystem::path TempFile(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         (name + "-" + std::to_string(::getpid()) + "-" +
          ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

TEST(PointerPolicyTest, WithTheLearnedPartAtZeroAndAHighPriorItPicksWhatUtilityPicks) {
  const auto world = testing::ManyDoorRoom();
  const std::vector<std::vector<RobotView>> fleets = {
      {Robot(0, 3.05, 2.05)},
      {Robot(0, 3.05, 2.05), Robot(1, 6.05, 4.05)},
      {Robot(0, 2.55, 1.55), Robot(1, 7.55, 4.55), Robot(2, 5.05, 3.05)},
      {Robot(0, 2.55, 1.55, false), Robot(1, 7.55, 4.55), Robot(2, 5.05, 3.05)},
  };
  for (const auto& robots : fleets) {
    std::vector<RobotView> with_goal = robots;
    if (!with_goal[0].needs_goal) with_goal[0].goal = Point2{2.05, 3.05};
    const DecisionContext context = world.Context(with_goal);
    UtilityStrategy utility;
    auto pointer = MakeUntrainedPointerStrategy(100.0);
    const auto expected = utility.Decide(context, Deadline::Never());
    const auto got = pointer->Decide(context, Deadline::Never());
    ASSERT_EQ(got.size(), expected.size());
    for (size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got[k].robot, expected[k].robot);
      ASSERT_EQ(got[k].target.has_value(), expected[k].target.has_value());
      if (got[k].target) {
        EXPECT_EQ(got[k].target->x, expected[k].target->x);
        EXPECT_EQ(got[k].target->y, expected[k].target->y);
      }
    }
  }
}

TEST(PointerPolicyTest, TheActorAndTheCriticsArePermutationInvariantOverCandidates) {
  torch::manual_seed(3);
  learned::PointerActor actor(F, G, H, 1.0, /*zero_query=*/false);
  learned::PointerCritic critic(F, G, H);
  const torch::Tensor x = torch::randn({3, 2, K, F});
  const torch::Tensor cx = torch::randn({3, 2, K, F + 1});
  const torch::Tensor robot = torch::randn({3, 2, G});
  torch::Tensor mask = torch::ones({3, 2, K});
  mask.index_put_({torch::indexing::Slice(), 1, torch::indexing::Slice(5, K)}, 0.0);
  const torch::Tensor prior = torch::randn({3, 2, K});
  // A permutation of the real slots 0..4 (the padded ones stay in place).
  const torch::Tensor perm = torch::tensor({3, 0, 4, 1, 2, 5, 6, 7}, torch::kLong);
  auto [logits, h] = actor->forward(x, robot, mask, prior, torch::Tensor());
  auto [logits_p, h_p] = actor->forward(x.index_select(2, perm), robot, mask.index_select(2, perm),
                                        prior.index_select(2, perm), torch::Tensor());
  EXPECT_TRUE(torch::allclose(logits.index_select(2, perm), logits_p, 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(h, h_p, 1e-4, 1e-5));
  const torch::Tensor q = critic->forward(cx, robot, mask);
  const torch::Tensor q_p =
      critic->forward(cx.index_select(2, perm), robot, mask.index_select(2, perm));
  EXPECT_TRUE(torch::allclose(q.index_select(2, perm), q_p, 1e-4, 1e-5));
  // Padded slots never win.
  EXPECT_LT(logits.index({0, 1, 6}).item<float>(), -1e8f);
}

TEST(PointerPolicyTest, CheckpointsRoundTrip) {
  PointerConfig config;
  config.learned_starts_at_zero = false;  // a non-trivial actor
  config.hidden = 16;
  config.seed = 5;
  PointerTrainer trainer(config);
  const auto full = TempFile("vrptr-full.ckpt");
  const auto actor = TempFile("vrptr-actor.pt");
  trainer.Save(full.string());
  trainer.SaveActor(actor.string());

  const auto loaded = PointerTrainer::Load(full.string());
  EXPECT_EQ(loaded->ActorParameters(), trainer.ActorParameters());
  EXPECT_EQ(loaded->config().hidden, 16);

  const auto world = testing::ManyDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 3.05, 2.05), Robot(1, 6.05, 4.05)};
  const DecisionContext context = world.Context(robots);
  const auto from_file = LoadPointerStrategy(actor.string());
  const auto in_memory = trainer.MakeGreedyStrategy();
  const auto a = from_file->Decide(context, Deadline::Never());
  const auto b = in_memory->Decide(context, Deadline::Never());
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(a[k].target && b[k].target);
    EXPECT_EQ(a[k].target->x, b[k].target->x);
    EXPECT_EQ(a[k].target->y, b[k].target->y);
  }
  EXPECT_THROW(PointerTrainer::Load(actor.string()), std::runtime_error);  // actor only
  std::filesystem::remove(full);
  std::filesystem::remove(actor);
}

TEST(PointerPolicyTest, TheServedVrptrSearchesTheRoundJointlyAndSearchZeroIsTheArgmax) {
  RegisterLearnedStrategies();
  const auto world = testing::TwoDoorRoom();
  // Both robots in the middle of the room: the joint round sends them through different doors.
  const std::vector<RobotView> robots = {Robot(0, 3.05, 2.05), Robot(1, 3.05, 1.55)};
  const DecisionContext context = world.Context(robots);
  const auto served = MakeStrategy("vrptr")->Decide(context, Deadline::Never());
  ASSERT_EQ(served.size(), 2u);
  ASSERT_TRUE(served[0].target && served[1].target);
  for (const DecisionRecord& d : served) {
    EXPECT_TRUE(IsTargetCell(world.map, world.costmap, *world.map.geometry().CellOf(*d.target)));
    EXPECT_EQ(d.cell.kind, CellKind::kGeodesic);
  }
  EXPECT_LT(std::min(served[0].target->x, served[1].target->x), 1.0);
  EXPECT_GT(std::max(served[0].target->x, served[1].target->x), 5.0);
  // search=0 is the checkpoint's argmax, exactly what LoadPointerStrategy gives by default.
  const auto argmax = MakeStrategy("vrptr:search=0")->Decide(context, Deadline::Never());
  const auto loaded =
      LoadPointerStrategy(ShippedPolicyPath("vrptr"))->Decide(context, Deadline::Never());
  ASSERT_EQ(argmax.size(), loaded.size());
  for (size_t k = 0; k < argmax.size(); ++k) {
    ASSERT_TRUE(argmax[k].target && loaded[k].target);
    EXPECT_EQ(*argmax[k].target, *loaded[k].target);
  }
  // The round search's keys (joint's) follow search=N: a depth far past the range is no limit.
  const auto deep = MakeStrategy("vrptr:search=3:depth=100")->Decide(context, Deadline::Never());
  ASSERT_EQ(deep.size(), served.size());
  for (size_t k = 0; k < deep.size(); ++k) {
    ASSERT_TRUE(deep[k].target);
    EXPECT_EQ(*deep[k].target, *served[k].target);
  }
  for (const char* bad : {"vrptr:search=33", "vrptr:search=x", "vrptr:bogus=2", "vrptr:depth=-1"}) {
    try {
      MakeStrategy(bad);
      ADD_FAILURE() << bad << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("search"), std::string::npos) << e.what();
    }
  }
}

// What a daemon's checkpoint keeps of vrptr (Strategy::SaveState): its GRU states and last
// known shares. A strategy restored from them decides the next round exactly as the one that
// went on, and its memory is then the same, byte for byte.
TEST(PointerPolicyTest, ItsMemoryRestoredItGoesOnAsIfNeverStopped) {
  RegisterLearnedStrategies();
  const auto world = testing::ManyDoorRoom();
  const std::vector<RobotView> first = {Robot(0, 3.05, 2.05), Robot(1, 6.05, 4.05)};
  const std::vector<RobotView> second = {Robot(0, 2.05, 2.55), Robot(1, 5.05, 3.05)};
  const auto on = MakeStrategy("vrptr:search=0");
  on->Reset(3);
  on->Decide(world.Context(first), Deadline::Never());
  const std::string saved = on->SaveState();
  EXPECT_FALSE(saved.empty());
  const auto went_on = on->Decide(world.Context(second), Deadline::Never());

  const auto restored = MakeStrategy("vrptr:search=0");
  restored->Reset(3);
  restored->RestoreState(saved);
  EXPECT_EQ(restored->SaveState(), saved);
  const auto resumed = restored->Decide(world.Context(second), Deadline::Never());
  ASSERT_EQ(resumed.size(), went_on.size());
  for (size_t k = 0; k < resumed.size(); ++k) EXPECT_EQ(resumed[k].target, went_on[k].target);
  EXPECT_EQ(restored->SaveState(), on->SaveState());
  // Not the same as starting afresh: the memory is part of the decision's state.
  const auto fresh = MakeStrategy("vrptr:search=0");
  fresh->Reset(3);
  fresh->Decide(world.Context(second), Deadline::Never());
  EXPECT_NE(fresh->SaveState(), on->SaveState());

  EXPECT_THROW(restored->RestoreState("not a memory"), std::invalid_argument);
  EXPECT_THROW(restored->RestoreState(saved.substr(0, saved.size() - 3)), std::invalid_argument);
}

TEST(PointerPolicyTest, ABadCheckpointIsRefusedNamingTheFile) {
  const auto junk = TempFile("vrptr-junk.pt");
  std::ofstream(junk) << "not a checkpoint";
  try {
    LoadPointerStrategy(junk.string());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(junk.string()), std::string::npos);
  }
  EXPECT_THROW(LoadPointerStrategy(ShippedPolicyPath("vrmatd3")), std::runtime_error);
  std::filesystem::remove(junk);
}

}  // namespace
}  // namespace vorex
