// The seds_gmm learner through the runtime: learning, certificates, and the reproduction
// of seed §4.3 under spatial and temporal perturbations.
#include <gtest/gtest.h>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/learner.hpp"
#include "rhr/sdk/stability.hpp"
#include "rhr/sdk/task_space.hpp"

namespace {

rhr::sdk::DemonstrationSet spiral_demos(bool with_velocity) {
  rhr::sdk::DemonstrationSet set;
  set.state_names = {"x", "y"};
  set.frame = "target";
  for (int d = 0; d < 4; ++d) {
    rhr::sdk::Demonstration demo;
    demo.id = d;
    const int n = 200;
    demo.time_s.resize(n);
    demo.position.resize(2, n);
    if (with_velocity) demo.velocity.resize(2, n);
    const double a = 0.5 + 0.15 * d, phase0 = 0.2 * d;
    for (int i = 0; i < n; ++i) {
      const double t = 4.0 * i / (n - 1);
      // Decays to exactly zero at t = 4: the demonstrations end on the target.
      const double e4 = std::exp(-4.8);
      const double s = a * (std::exp(-1.2 * t) - e4) / (1 - e4);
      const double ds = a * (-1.2 * std::exp(-1.2 * t)) / (1 - e4);
      demo.time_s[i] = t;
      demo.position.col(i) << s * std::cos(1.5 * t + phase0), s * std::sin(1.5 * t + phase0);
      if (with_velocity) {
        demo.velocity.col(i) << ds * std::cos(1.5 * t + phase0) -
                                    1.5 * s * std::sin(1.5 * t + phase0),
            ds * std::sin(1.5 * t + phase0) + 1.5 * s * std::cos(1.5 * t + phase0);
      }
    }
    set.demos.push_back(demo);
  }
  return set;
}

struct Fixture {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  rhr::core::ComponentHandle handle;
  rhr::sdk::Learner* learner = nullptr;
  explicit Fixture(rhr::sdk::Params p = {}) {
    handle = loader.create("seds_gmm", rhr::sdk::Kind::Learner);
    learner = handle.as<rhr::sdk::Learner>();
    p.apply_defaults(handle.info().parameters);
    learner->configure({}, p);
  }
};

Eigen::VectorXd integrate(const rhr::sdk::Policy& p, Eigen::VectorXd x, double dt, int steps) {
  for (int i = 0; i < steps; ++i) x += dt * p.velocity(x);
  return x;
}

}  // namespace

TEST(SedsGmmLearner, LearnsACertifiedModelThatReachesTheTarget) {
  Fixture f;
  int reports = 0;
  const auto model = f.learner->learn(spiral_demos(false), [&](const rhr::sdk::LearnProgress& p) {
    EXPECT_GE(p.fraction, 0);
    EXPECT_LE(p.fraction, 1);
    ++reports;
    return true;
  });
  EXPECT_GT(reports, 2);
  EXPECT_EQ(model.method, "seds");
  ASSERT_EQ(model.stability_margins.size(), model.components());
  for (double m : model.stability_margins) EXPECT_LT(m, 0);
  EXPECT_NEAR(model.target.norm(), 0, 1e-9);
  EXPECT_NEAR(model.priors.sum(), 1, 1e-9);
  EXPECT_EQ(model.metadata.at("demonstrations"), "4");
  // The certificate recomputed from the stored mixture is the one the learner claims.
  const rhr::sdk::StabilityCertificate cert = rhr::sdk::certify(model);
  EXPECT_TRUE(cert.certified) << cert.reason;
  ASSERT_EQ(cert.max_eigenvalues.size(), model.components());
  for (std::size_t k = 0; k < model.components(); ++k) {
    EXPECT_NEAR(cert.max_eigenvalues[k], model.stability_margins[k], 1e-9) << "component " << k;
    EXPECT_LT(cert.attractor_offsets[k], cert.attractor_tolerance) << "component " << k;
  }
  auto policy = f.learner->policy(model);
  const auto set = spiral_demos(false);
  for (const auto& d : set.demos) {
    const Eigen::VectorXd start = d.position.col(0);
    const Eigen::VectorXd end = integrate(*policy, start, 0.002, 10000);
    EXPECT_LT(end.norm(), 1e-3 * start.norm()) << "from " << start.transpose();
  }
}

TEST(SedsGmmLearner, ConvergesUnderSpatialAndTemporalPerturbations) {
  Fixture f;
  const auto model = f.learner->learn(spiral_demos(true), nullptr);
  auto policy = f.learner->policy(model);
  // Spatial: the target moves by (0.2, -0.1) half-way; the robot follows the field in the
  // new target's frame and still arrives.
  Eigen::Vector2d target(0, 0), x(0.6, 0.1);
  for (int i = 0; i < 12000; ++i) {
    if (i == 1000) target << 0.2, -0.1;
    const Eigen::VectorXd rel = x - target;
    x += 0.002 * policy->velocity(rel);
  }
  EXPECT_LT((x - target).norm(), 1e-3);
  // Temporal: the robot is held still for 2 s, then released; the model has no clock.
  Eigen::VectorXd y(2);
  y << 0.6, 0.1;
  for (int i = 0; i < 500; ++i) y += 0.002 * policy->velocity(y);
  const Eigen::VectorXd held = y;
  for (int i = 0; i < 1000; ++i) (void)policy->velocity(y);  // time passes, nothing moves
  EXPECT_EQ(y, held);
  y = integrate(*policy, y, 0.002, 12000);
  EXPECT_LT(y.norm(), 1e-3);
}

TEST(SedsGmmLearner, GmrModelsAreRefusedUnlessAllowed) {
  rhr::sdk::Params p;
  p.set("method", std::string("gmr"));
  Fixture f(p);
  const auto model = f.learner->learn(spiral_demos(true), nullptr);
  EXPECT_EQ(model.method, "gmr");
  EXPECT_TRUE(model.stability_margins.empty());
  EXPECT_THROW(f.learner->policy(model), std::invalid_argument);
  p.set("allow_uncertified", true);
  Fixture g(p);
  EXPECT_NO_THROW(g.learner->policy(model));
}

TEST(SedsGmmLearner, ACertificateWrittenIntoAModelIsNotTrusted) {
  // A GMR model given a hand-written certificate (every margin negative) is still refused:
  // policy() recomputes the conditions from the mixture itself.
  rhr::sdk::Params p;
  p.set("method", std::string("gmr"));
  Fixture f(p);
  auto gmr = f.learner->learn(spiral_demos(true), nullptr);
  gmr.stability_margins.assign(gmr.components(), -1.0);
  try {
    (void)f.learner->policy(gmr);
    FAIL() << "an uncertified GMR model was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is not certified stable: component "), std::string::npos)
        << e.what();
  }
  // A SEDS model whose means were edited keeps its (true) eigenvalues but no longer has
  // its attractor at the target: refused too, naming the component.
  Fixture g;
  auto seds = g.learner->learn(spiral_demos(false), nullptr);
  ASSERT_TRUE(rhr::sdk::certify(seds).certified);
  const std::size_t last = seds.components() - 1;
  seds.means[last].tail(2) += Eigen::Vector2d(0.05, -0.05);
  try {
    (void)g.learner->policy(seds);
    FAIL() << "a SEDS model with an edited mean was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("component " + std::to_string(last) + ": its field vanishes"),
        std::string::npos)
        << e.what();
  }
}

TEST(SedsGmmLearner, BadDemonstrationsAreClearErrors) {
  Fixture f;
  rhr::sdk::DemonstrationSet empty;
  empty.state_names = {"x"};
  EXPECT_THROW(f.learner->learn(empty, nullptr), std::invalid_argument);
  auto set = spiral_demos(false);
  set.demos[1].position(0, 5) = std::nan("");
  EXPECT_THROW(f.learner->learn(set, nullptr), std::invalid_argument);
  set = spiral_demos(false);
  set.demos[2].time_s[10] = set.demos[2].time_s[9];
  try {
    f.learner->learn(set, nullptr);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("demonstration 2: time is not increasing at sample 10"),
              std::string::npos);
  }
  rhr::sdk::SkillModel other;
  other.method = "dmp";
  EXPECT_THROW(f.learner->policy(other), std::invalid_argument);
}

namespace {

// Four demonstrations of the HOAP-3 right hand moving to a goal, from varied starts, as
// joint trajectories mapped to [x, s, phi] in the goal's frame (seed §4.2.3).
rhr::sdk::DemonstrationSet hoap3_reaches() {
  const auto model = rhr::sdk::RobotModel::from_urdf_file(RHR_TEST_MODELS_DIR "/hoap3/hoap3.urdf");
  const Eigen::VectorXd rest =
      model.clamp(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof())));
  const char* joints[] = {"r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow",
                          "r_wrist"};
  const double goal[] = {0.9, -0.3, 0.2, -0.9, 0.3};
  Eigen::VectorXd q_goal = rest;
  for (int j = 0; j < 5; ++j)
    q_goal[static_cast<Eigen::Index>(*model.joint_index(joints[j]))] = goal[j];
  const Eigen::Isometry3d target = model.link_pose(q_goal, "r_hand_tip");
  std::vector<rhr::sdk::JointTrajectory> trs;
  for (int d = 0; d < 4; ++d) {
    rhr::sdk::JointTrajectory tr;
    tr.id = d;
    const int n = 150;
    tr.time_s = Eigen::VectorXd::LinSpaced(n, 0, 2);
    tr.q.resize(static_cast<Eigen::Index>(model.dof()), n);
    Eigen::VectorXd q0 = rest;
    q0[static_cast<Eigen::Index>(*model.joint_index("r_shoulder_pitch"))] = 0.1 * d;
    q0[static_cast<Eigen::Index>(*model.joint_index("r_shoulder_roll"))] = -0.1 - 0.05 * d;
    q0[static_cast<Eigen::Index>(*model.joint_index("r_elbow"))] = -0.2;
    for (int i = 0; i < n; ++i) {
      const double u = static_cast<double>(i) / (n - 1);
      const double s = 1 - (1 - u) * (1 - u) * (1 - u);  // smooth arrival
      tr.q.col(i) = q0 + s * (q_goal - q0);
    }
    trs.push_back(tr);
  }
  return rhr::sdk::to_task_space(model, "r_hand_tip", trs, target, rhr::sdk::TaskSpaceParts::Both,
                                 rhr::sdk::OrientationCoordinates::AxisAngle);
}

rhr::sdk::DemonstrationSet rows(const rhr::sdk::DemonstrationSet& set, Eigen::Index from,
                                Eigen::Index count) {
  rhr::sdk::DemonstrationSet out;
  out.frame = set.frame;
  for (Eigen::Index i = 0; i < count; ++i) {
    out.state_names.push_back(set.state_names[static_cast<std::size_t>(from + i)]);
  }
  for (const auto& d : set.demos) {
    rhr::sdk::Demonstration c = d;
    c.position = d.position.middleRows(from, count);
    out.demos.push_back(c);
  }
  return out;
}

}  // namespace

TEST(SedsGmmLearner, CoupledAndDecoupledPositionAndOrientationModelsReachTheGoal) {
  const auto set = hoap3_reaches();
  ASSERT_EQ(set.state_names.size(), 7u);
  rhr::sdk::Params p;
  p.set("k", std::int64_t{3});
  Fixture f(p);
  // Coupled: one 7-D system over [x, s, phi].
  const auto coupled = f.learner->learn(set, nullptr);
  auto coupled_policy = f.learner->policy(coupled);
  // Decoupled: position (3-D) and orientation (4-D) learned apart, run side by side.
  const auto pos = f.learner->learn(rows(set, 0, 3), nullptr);
  const auto ori = f.learner->learn(rows(set, 3, 4), nullptr);
  const rhr::sdk::DecoupledPolicy decoupled(f.learner->policy(pos), f.learner->policy(ori));
  Eigen::VectorXd target(7);
  target << pos.target, ori.target;
  for (const auto& d : set.demos) {
    const Eigen::VectorXd start = d.position.col(0);
    const double size = (start - coupled.target).norm();
    const Eigen::VectorXd end_c = integrate(*coupled_policy, start, 0.002, 50000);
    EXPECT_LT((end_c - coupled.target).norm(), 1e-3 * size) << "coupled, demo " << d.id;
    const Eigen::VectorXd end_d = integrate(decoupled, start, 0.002, 50000);
    EXPECT_LT((end_d - target).norm(), 1e-3 * size) << "decoupled, demo " << d.id;
    // The hand arrives at the goal pose: position at the origin of the goal frame.
    EXPECT_LT(end_c.head<3>().norm(), 1e-3) << d.id;
  }
}
