// The demo summary's count of how episodes end (demo/report.h): outcomes
// grouped by class, the world's failures by their kind's name.
#include <gtest/gtest.h>

#include "demo/report.h"

namespace i2a::demo {
namespace {

TEST(DemoReport, OutcomesAreGroupedByClass) {
  EXPECT_EQ(outcome_class("success", world::FailureKind::kNone), "success");
  EXPECT_EQ(outcome_class("object off its goal", world::FailureKind::kNone), "object off its goal");
  EXPECT_EQ(outcome_class("world: robot body left_finger hit object 1 at step 1756 (1.013217 mm deep)", world::FailureKind::kRobotObject),
            "world: robot-object contact");
  EXPECT_EQ(outcome_class("world: grasp of object 0 refused at step 9: a box face turned 31 deg from the pads (at most 20 deg)",
                          world::FailureKind::kGraspTurnTooLarge),
            "world: grasp: turned too far");
  EXPECT_EQ(outcome_class("chunk 1 rejected: collision check: rejected: collision of hand with point scene at (0, 0, 0)", world::FailureKind::kNone),
            "chunk rejected: collision check");
  EXPECT_EQ(outcome_class("chunk 3 rejected: unreachable: IK did not converge", world::FailureKind::kNone), "chunk rejected: unreachable");
  EXPECT_EQ(outcome_class("inference 2 failed: bad shape", world::FailureKind::kNone), "inference failed");
  EXPECT_EQ(outcome_class("error: goal stage: goal: T_obj registration failed: no hypothesis fits", world::FailureKind::kNone), "error");
}

TEST(DemoReport, SummaryCountsEndingsBeforeTheSuccessLine) {
  DemoReport r;
  const char* endings[] = {"world: robot-object contact", "success", "world: robot-object contact", "chunk rejected: collision check"};
  for (const char* e : endings) {
    EpisodeLine l;
    l.ending = e;
    l.outcome = e;
    l.success = std::string(e) == "success";
    r.episodes.push_back(l);
  }
  // An episode that did not run (i2a demo records only its error).
  EpisodeLine failed;
  failed.outcome = "error: goal stage: T_obj registration failed";
  r.episodes.push_back(failed);
  const std::string s = summary_text(r);
  EXPECT_NE(s.find("episodes end: world: robot-object contact 2, chunk rejected: collision check 1, error 1, success 1\nsuccess: 1/5\n"), std::string::npos) << s;
}

}  // namespace
}  // namespace i2a::demo
