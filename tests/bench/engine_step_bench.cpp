// Per-step cost of the simulation loop: a bare Bullet step against a step
// plus everything the controller and the constraints read each step (the
// DynamicsView with 3 task frames and 8 point-obstacle distances), for the
// KUKA LWR (7 DOF) and the iCub upper body (17 DOF). The bare step is timed
// both ways SimWorld can take it: the default direct multibody step and
// Bullet's world pipeline, stepSimulation (WorldOptions::use_world_pipeline;
// both give bitwise the same states, tests/engine/sim_world_step_test.cpp).
#include "safeprio/engine/sim/sim_world.hpp"
#include "safeprio/engine/model/urdf_loader.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

namespace {

using namespace safeprio::engine;

struct Setup {
  std::unique_ptr<RobotModel> model;
  std::vector<std::string> frames;       // 3 task frames
  std::vector<std::string> check_points; // 4 check points × 2 obstacles = 8 distances
  Eigen::VectorXd q0;
};

Setup lwr() {
  Setup s;
  s.model = std::make_unique<RobotModel>(load_urdf(std::string(SAFEPRIO_SOURCE_DIR) +
                                                   "/assets/robots/kuka_lwr4/kuka_lwr4.urdf"));
  s.frames = {"ee", "dh_frame_4", "dh_frame_6"};
  s.check_points = {"ee", "dh_frame_6", "dh_frame_5", "dh_frame_4"};
  s.q0 = Eigen::VectorXd(7);
  s.q0 << 0, 1.5708, 0, -1.5708, 0, 1.5708, 0;
  return s;
}

Setup icub() {
  Setup s;
  const std::string dir = std::string(SAFEPRIO_SOURCE_DIR) + "/../shared/real-models/icub";
  if (!std::filesystem::exists(dir + "/model.urdf")) return s;
  LoadOptions options;
  options.actuated_joints = {"torso_pitch", "torso_roll", "torso_yaw"};
  for (const char* side : {"r_", "l_"}) {
    for (const char* j : {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch",
                          "wrist_yaw"}) {
      options.actuated_joints.push_back(std::string(side) + j);
    }
  }
  options.packages["iCub"] = dir;
  s.model = std::make_unique<RobotModel>(load_urdf(dir + "/model.urdf", options));
  s.frames = {"r_hand", "r_elbow_1", "l_hand"};
  s.check_points = {"r_hand", "r_forearm", "r_elbow_1", "r_shoulder_1"};
  s.q0 = Eigen::VectorXd::Zero(17);
  s.q0[3] = s.q0[10] = -0.5;
  s.q0[4] = s.q0[11] = 0.5;
  s.q0[6] = s.q0[13] = 0.9;
  return s;
}

const Setup& cached(bool is_icub) {
  static const Setup lwr_setup = lwr();
  static const Setup icub_setup = icub();
  return is_icub ? icub_setup : lwr_setup;
}

void add_walls(SimWorld& world) {
  Pose wall;
  wall.translation_m = {0.125, -0.5, 0.725};
  world.add_box("wall_1", wall, {0.175, 0.005, 0.275});
  wall.translation_m = {-0.4, -0.275, 0.725};
  world.add_box("wall_2", wall, {0.005, 0.175, 0.275});
}

// Gravity compensation keeps the robot near its start, so every iteration
// simulates the same kind of state; the reset every 2000 steps is amortized.
void run(benchmark::State& state, bool is_icub, bool full, bool world_pipeline = false) {
  const Setup& s = cached(is_icub);
  if (!s.model) {
    state.SkipWithError("iCub model (../shared/real-models/icub) is absent");
    return;
  }
  WorldOptions options;
  options.use_world_pipeline = world_pipeline;
  SimWorld world(*s.model, options);
  add_walls(world);
  for (const auto& f : s.frames) world.request_frame(f);
  for (const auto& c : s.check_points) world.add_check_point(c, 0.0);
  auto view = world.make_view();
  Eigen::MatrixXd distances(world.n_check_points(), static_cast<Eigen::Index>(world.obstacles().size()));
  world.reset(s.q0, Eigen::VectorXd::Zero(world.dof()));
  world.update_view(view);
  const Eigen::VectorXd tau_hold = view.bias;
  int k = 0;
  for (auto _ : state) {
    if (++k == 2000) {
      k = 0;
      world.reset(s.q0, Eigen::VectorXd::Zero(world.dof()));
    }
    if (full) {
      world.update_view(view);
      world.check_point_distances(distances);
      benchmark::DoNotOptimize(distances.data());
      world.step(view.bias);
    } else {
      world.step(tau_hold);
    }
    benchmark::DoNotOptimize(world.q().data());
  }
}

void BM_LwrBareBulletStep(benchmark::State& state) { run(state, false, false); }
void BM_LwrBareWorldPipelineStep(benchmark::State& state) { run(state, false, false, true); }
void BM_LwrStepViewDistances(benchmark::State& state) { run(state, false, true); }
void BM_IcubBareBulletStep(benchmark::State& state) { run(state, true, false); }
void BM_IcubBareWorldPipelineStep(benchmark::State& state) { run(state, true, false, true); }
void BM_IcubStepViewDistances(benchmark::State& state) { run(state, true, true); }

BENCHMARK(BM_LwrBareBulletStep);
BENCHMARK(BM_LwrBareWorldPipelineStep);
BENCHMARK(BM_LwrStepViewDistances);
BENCHMARK(BM_IcubBareBulletStep);
BENCHMARK(BM_IcubBareWorldPipelineStep);
BENCHMARK(BM_IcubStepViewDistances);

}  // namespace
