// Example 06: a large obstacle (paper section III). Four drones in a line
// meet an 8 m wall across their path; each sees only what its own depth
// camera shows. One drone declares the large obstacle (Alg. 1) and starts
// the collaborative boundary search (ActivationMsg to the drones beyond it
// on each side), a drone that finds the wall's end broadcasts p_b and the
// core guide point g_c (BoundaryResolvedMsg) and re-plans the virtual core
// through g_c; every drone then computes its ALAS guide point (eq. 11-14).
// The loop prints each step of that from what Agent::step returns
// (sim::append_search_events), and computes the guide formation with
// vcore::assign::alas as the agents do.
#include <algorithm>
#include <cstdio>
#include <optional>
#include <vector>

#include "vcore/agent/agent.hpp"
#include "vcore/assign/alas.hpp"
#include "vcore/formation/formation_template.hpp"
#include "vcore/map/voxel_grid.hpp"
#include "vcore/sim/bus.hpp"
#include "vcore/sim/search_events.hpp"
#include "vcore/sim/sensing.hpp"
#include "vcore/sim/world.hpp"

using namespace vcore;

int main() {
  const int n = 4;
  const Vec3List starts = {Vec3(0, -3, 1), Vec3(0, -1, 1), Vec3(0, 1, 1), Vec3(0, 3, 1)};
  Vec3List goals;
  for (const Vec3& s : starts) goals.push_back(s + Vec3(20, 0, 0));

  // The true world (for the cameras and the collision check): an 8 m wall at x = 9.
  sim::World world(Box3(Vec3(-5, -15, 0), Vec3(28, 15, 3)));
  world.add(sim::Box{Vec3(9, 0.5, 1.5), Vec3(0.5, 8, 3), 0.0});

  map::VoxelGridConfig gc;
  gc.bounds = world.bounds();
  gc.inflation = 0.3;
  sim::DepthCameraConfig cam_cfg;  // 87 x 58 deg, 5 m, 15 Hz (the paper's camera)
  std::vector<std::unique_ptr<map::VoxelGrid>> maps;  // unknown until seen
  std::vector<sim::DepthCamera> cams;
  agent::AgentConfig cfg;  // kVirtualCore, large_obstacle_handling on, delta = 4 m
  cfg.num_drones = n;
  cfg.starts = starts;
  cfg.goals = goals;
  cfg.core.speed = 1.0;
  // A generous replan budget (the default is 2 ms of CPU time), so that what
  // this example prints does not depend on how fast or loaded the machine is.
  cfg.planner.time_budget_ms = 20.0;
  std::vector<agent::Agent> agents;
  for (int i = 0; i < n; ++i) {
    maps.push_back(std::make_unique<map::VoxelGrid>(gc));
    cams.emplace_back(cam_cfg);
    agents.emplace_back(cfg, i, *maps.back());
  }
  sim::Bus bus(n, sim::BusConfig{});

  const formation::FormationTemplate tmpl(starts, goals, formation::FormationConfig{cfg.radius_margin, std::nullopt});
  std::vector<State> state(n);
  std::vector<double> yaw(n, 0.0), next_frame(n, 0.0);
  std::vector<std::optional<spline::UniformBSpline>> traj(n);
  for (int i = 0; i < n; ++i) state[i].position = starts[i];
  std::vector<comm::Message> inbox;
  std::vector<sim::TrialEvent> events;
  const double dt = 0.01;
  double t = 0.0;
  bool all_home = false;
  for (; t < 60.0 && !all_home; t += dt) {
    bus.set_time(t);
    for (int i = 0; i < n; ++i) {
      if (t >= next_frame[i]) {  // the drone's camera into its own map
        yaw[i] = sim::camera_yaw(state[i].velocity, yaw[i]);
        cams[i].sense(world, state[i].position, yaw[i], *maps[i]);
        next_frame[i] += cams[i].period();
      }
      inbox.clear();
      bus.endpoint(i).receive(inbox);
      for (const auto& m : inbox) agents[i].on_message(m, t);
      agents[i].on_odometry(state[i], t);
      agent::StepResult r = agents[i].step(t);
      // What this step did about the obstacle, as the replay page's events
      // (sim::append_search_events reads r: the declaration, p_b of a new
      // BoundaryResolvedMsg, the core re-plan through g_c).
      const std::size_t first = events.size();
      sim::append_search_events(t, t, i, state[i].position, r, events);
      for (std::size_t e = first; e < events.size(); ++e) {
        const sim::TrialEvent& ev = events[e];
        std::printf("t=%5.2f drone %d: %-15s at (%.1f, %.1f)\n", t, i, ev.kind.c_str(), ev.position.x(),
                    ev.position.y());
        if (ev.kind != "core_replanned" || e == first || events[e - 1].kind != "boundary_point") continue;
        // ALAS (eq. 11-14) as each agent runs it: assignment phi and scale s
        // of the drones' positions onto the formation slots (s <= 1, guide
        // points >= 1 m apart); the guide formation is centred on the core
        // at g_c: g_j = g_c + s * offset_phi(j).
        const Vec3 g_c = ev.position;
        Vec3List positions, slots;
        for (int j = 0; j < n; ++j) {
          positions.push_back(state[j].position);
          slots.push_back(g_c + tmpl.offset(j));
        }
        assign::AlasConfig ac;
        ac.s_max = 1.0;
        ac.min_separation = 1.0;
        const assign::AlasResult g = assign::alas(positions, slots, ac);
        std::printf("        ALAS: s = %.2f, guide points", g.scale);
        for (int j = 0; j < n; ++j) {
          const Vec3 gj = g_c + g.scale * tmpl.offset(g.assignment[j]);
          std::printf(" d%d->(%.1f, %.1f)", j, gj.x(), gj.y());
        }
        std::printf("\n");
      }
      for (const auto& m : r.outbox) {
        if (const auto* a = std::get_if<comm::ActivationMsg>(&m))
          std::printf("t=%5.2f drone %d: activation -> drone %d (search along %+.0f y)\n", t, i, a->receiver,
                      a->search_direction.y());
        bus.endpoint(i).publish(m);
      }
      if (r.trajectory) traj[i] = std::move(r.trajectory);
    }
    all_home = true;
    for (int i = 0; i < n; ++i) {
      if (traj[i]) {
        const double te = std::min(t + dt, traj[i]->end_time());
        state[i] = State{traj[i]->position(te), te < traj[i]->end_time() ? traj[i]->velocity(te) : Vec3::Zero(),
                         Vec3::Zero()};
      }
      if (world.distance(state[i].position) < 0.2) {  // body radius
        std::printf("drone %d hit the wall at t = %.2f s\n", i, t);
        return 1;
      }
      all_home = all_home && agents[i].arrived();
    }
  }
  auto count = [&](const char* kind) {
    return std::count_if(events.begin(), events.end(), [&](const sim::TrialEvent& e) { return e.kind == kind; });
  };
  const auto declared = count("large_obstacle"), resolved = count("boundary_point"), replans = count("core_replanned");
  std::printf("wall: home %s after %.1f s; %ld declaration(s), %ld resolution(s), %ld core re-plan(s)\n",
              all_home ? "yes" : "no", t, static_cast<long>(declared), static_cast<long>(resolved),
              static_cast<long>(replans));
  return all_home && declared > 0 && resolved > 0 && replans > 0 ? 0 : 1;
}
