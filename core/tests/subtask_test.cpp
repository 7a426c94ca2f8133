// A mission's subtasks judged from the commands and from the plant's ground truth
// (RunReport::subtasks, the graph's `report.subtasks`).
#include <gtest/gtest.h>

#include "rhr/core/runtime/run_report.hpp"

namespace {

using rhr::core::CommandRecord;
using rhr::core::RobotRecord;
using rhr::core::SubtaskSpec;

std::vector<CommandRecord> carried() {
  return {{"operator", 3, "GOTO OBJECT(antenna)", "COMPLETED", 5, 30},
          {"operator", 4, "GRAB OBJECT(antenna)", "COMPLETED", 30, 40},
          {"operator", 5, "GOTO OBJECT(antenna_site)", "COMPLETED", 40, 150},
          {"operator", 6, "DROP OBJECT(antenna)", "COMPLETED", 150, 160},
          {"operator", 7, "USE OBJECT(spoon)", "KO 452 no skill", 160, 161},
          {"operator", 8, "USE OBJECT(spoon)", "COMPLETED", 200, 230}};
}

std::map<std::string, RobotRecord> robot_with(const std::array<double, 3>& antenna_end,
                                              double spoon_rise) {
  RobotRecord r;
  r.objects_start = {{"antenna", {1.6, -0.25, 0.16}},
                     {"antenna_site", {10.5, 0, 0.08}},
                     {"spoon", {6.7, 0.45, 0.2}}};
  r.objects_end = r.objects_start;
  r.objects_end["antenna"] = antenna_end;
  r.objects_end["spoon"][2] += spoon_rise;
  return {{"robot", r}};
}

TEST(Subtasks, TheCommandsWordIsCheckedAgainstTheGroundTruth) {
  SubtaskSpec one;
  one.name = "I";
  one.from = "GOTO OBJECT(antenna)";
  one.to = "DROP OBJECT(antenna)";
  one.on_object = "antenna";
  one.on_place = "antenna_site";
  SubtaskSpec three;
  three.name = "III";
  three.from = three.to = "USE OBJECT(spoon)";
  three.allow = {452};
  three.lifted = "spoon";

  auto done =
      rhr::core::judge_subtasks({one, three}, carried(), robot_with({10.52, 0.03, 0.16}, 0.05));
  ASSERT_EQ(done.size(), 2u);
  EXPECT_TRUE(done[0].ok) << done[0].why;
  EXPECT_EQ(done[0].start_s, 5);
  EXPECT_EQ(done[0].end_s, 160);
  EXPECT_TRUE(done[1].ok) << done[1].why;
  EXPECT_EQ(done[1].commands, 2u);

  // Every command completed, but the antenna toppled off the site and the spoon stayed.
  auto toppled =
      rhr::core::judge_subtasks({one, three}, carried(), robot_with({10.20, -0.37, 0.0}, 0.0));
  EXPECT_FALSE(toppled[0].ok);
  EXPECT_EQ(toppled[0].why,
            "antenna is not on antenna_site in ground truth: it ended at (10.200, -0.370, "
            "0.000), 0.476 m from its centre");
  EXPECT_FALSE(toppled[1].ok);
  EXPECT_EQ(toppled[1].why,
            "spoon was not lifted in ground truth: it rose 0.000 m (at least 0.03)");

  // Without a plant that knows the objects, the subtask cannot be judged done.
  auto blind = rhr::core::judge_subtasks({one}, carried(), {});
  EXPECT_FALSE(blind[0].ok);
  EXPECT_EQ(blind[0].why, "no ground truth of antenna and antenna_site");
}

}  // namespace
