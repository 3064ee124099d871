// The paper's values (section IV-A) are defined once (vcore/core/paper.hpp)
// and every config that holds one starts from it: the scenario, the agent
// and the modules cannot drift apart.
#include <gtest/gtest.h>

#include "vcore/agent/agent.hpp"
#include "vcore/core/paper.hpp"
#include "vcore/formation/core_planner.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/formation/speed_allocation.hpp"
#include "vcore/obstacle/detector.hpp"
#include "vcore/opt/local_planner.hpp"
#include "vcore/sim/scenario.hpp"

using namespace vcore;

TEST(PaperValues, AreSectionIVAs) {
  // "R ... xi_max + 0.5 m, the weights ... 1, 0.1, 0.5, 0.5, 0.5, ... delta
  // ... 4 m, ... tau ... 0.5 m, and T_d is set to 3 s."
  EXPECT_DOUBLE_EQ(paper::kRadiusMargin, 0.5);
  EXPECT_DOUBLE_EQ(paper::kLambdaSmooth, 1.0);
  EXPECT_DOUBLE_EQ(paper::kLambdaFeasibility, 0.1);
  EXPECT_DOUBLE_EQ(paper::kLambdaCollision, 0.5);
  EXPECT_DOUBLE_EQ(paper::kLambdaSwarm, 0.5);
  EXPECT_DOUBLE_EQ(paper::kLambdaCore, 0.5);
  EXPECT_DOUBLE_EQ(paper::kLargeObstacleDelta, 4.0);
  EXPECT_DOUBLE_EQ(paper::kDeviationTau, 0.5);
  EXPECT_DOUBLE_EQ(paper::kCheckHorizon, 3.0);
}

TEST(PaperValues, EveryConfigStartsFromThem) {
  const opt::PlannerConfig pc;
  EXPECT_EQ(pc.lambda_s, paper::kLambdaSmooth);
  EXPECT_EQ(pc.lambda_d, paper::kLambdaFeasibility);
  EXPECT_EQ(pc.lambda_c, paper::kLambdaCollision);
  EXPECT_EQ(pc.lambda_w, paper::kLambdaSwarm);
  const formation::CoreConfig cc;
  EXPECT_EQ(cc.lambda_s, paper::kLambdaSmooth);
  EXPECT_EQ(cc.lambda_d, paper::kLambdaFeasibility);
  const formation::SpeedAllocationConfig sa;
  EXPECT_EQ(sa.tau, paper::kDeviationTau);
  EXPECT_EQ(sa.check_horizon, paper::kCheckHorizon);
  EXPECT_EQ(obstacle::DetectorConfig{}.large_threshold, paper::kLargeObstacleDelta);
  EXPECT_EQ(formation::FormationConfig{}.margin, paper::kRadiusMargin);
  const agent::AgentConfig ac;
  EXPECT_EQ(ac.radius_margin, paper::kRadiusMargin);
  EXPECT_EQ(ac.planner.lambda_s, paper::kLambdaSmooth);
  EXPECT_EQ(ac.planner.lambda_d, paper::kLambdaFeasibility);
  EXPECT_EQ(ac.planner.lambda_c, paper::kLambdaCollision);
  EXPECT_EQ(ac.planner.lambda_w, paper::kLambdaSwarm);
  EXPECT_EQ(ac.lambda_core, paper::kLambdaCore);
  EXPECT_EQ(ac.core.lambda_s, paper::kLambdaSmooth);
  EXPECT_EQ(ac.allocation.tau, paper::kDeviationTau);
  EXPECT_EQ(ac.allocation.check_horizon, paper::kCheckHorizon);
  EXPECT_EQ(ac.detector.large_threshold, paper::kLargeObstacleDelta);
  const sim::PlannerSpec ps;
  EXPECT_EQ(ps.lambda.smooth, paper::kLambdaSmooth);
  EXPECT_EQ(ps.lambda.feasibility, paper::kLambdaFeasibility);
  EXPECT_EQ(ps.lambda.collision, paper::kLambdaCollision);
  EXPECT_EQ(ps.lambda.swarm, paper::kLambdaSwarm);
  EXPECT_EQ(ps.lambda.core, paper::kLambdaCore);
  EXPECT_EQ(ps.large_obstacle_delta, paper::kLargeObstacleDelta);
  EXPECT_EQ(ps.deviation_tau, paper::kDeviationTau);
  EXPECT_EQ(ps.check_horizon, paper::kCheckHorizon);
  EXPECT_EQ(sim::CoreSpec{}.radius_margin, paper::kRadiusMargin);
}
