#include "armkit/kinematics/torque_budget.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "armkit/kinematics/statics.hpp"

namespace armkit {

std::vector<TorqueBudgetRow> torque_budget(const KinematicChain& chain, const ServoTable& servos,
                                           const TorqueBudgetSettings& settings) {
  const RobotModel& model = chain.model();
  TreeWorkspace ws(model);
  const std::vector<PointMass> payload{
      {model.link_index(chain.tip_link()), settings.payload, chain.X_tip_tcp().translation()}};
  const int n = chain.dof();
  VecX lo = chain.lower(), hi = chain.upper();
  for (int i = 0; i < n; ++i)
    if (chain.is_continuous(i)) lo[i] = -std::numbers::pi, hi[i] = std::numbers::pi;
  VecX q_model = model.neutral_configuration();
  auto torque_of = [&](const VecX& q, int i) {
    chain.write_into_model(q, q_model);
    const VecX tau = gravity_torques(model, ws, q_model, payload);
    return std::abs(tau[chain.model_positions()[static_cast<size_t>(i)]]);
  };
  std::mt19937_64 rng(settings.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<VecX> samples;
  for (int s = 0; s < settings.samples; ++s) {
    VecX q(n);
    for (int k = 0; k < n; ++k) q[k] = lo[k] + u(rng) * (hi[k] - lo[k]);
    samples.push_back(q);
  }
  std::vector<TorqueBudgetRow> rows;
  for (int i = 0; i < n; ++i) {
    TorqueBudgetRow row;
    row.joint = model.joint(chain.variable_joints()[static_cast<size_t>(i)]).name;
    VecX best = chain.neutral();
    double best_t = torque_of(best, i);
    for (const VecX& q : samples) {
      const double t = torque_of(q, i);
      if (t > best_t) best_t = t, best = q;
    }
    for (int pass = 0; pass < settings.refine_passes; ++pass) {
      for (int k = 0; k < n; ++k) {
        VecX q = best;
        for (int g = 0; g < settings.refine_grid; ++g) {
          q[k] = lo[k] + (hi[k] - lo[k]) * g / (settings.refine_grid - 1);
          const double t = torque_of(q, i);
          if (t > best_t) best_t = t, best = q;
        }
      }
    }
    // Pattern search from the best grid point, halving the step down to 1e-7 of the range.
    for (double step = 1.0 / settings.refine_grid; step > 1e-7; step *= 0.5) {
      bool improved = true;
      while (improved) {
        improved = false;
        for (int k = 0; k < n; ++k) {
          for (double dir : {1.0, -1.0}) {
            VecX q = best;
            q[k] = std::clamp(q[k] + dir * step * (hi[k] - lo[k]), lo[k], hi[k]);
            const double t = torque_of(q, i);
            if (t > best_t + 1e-15) best_t = t, best = q, improved = true;
          }
        }
      }
    }
    row.gravity_torque = best_t;
    row.worst_q = best;
    if (const ServoJoint* sj = servos.find(row.joint)) {
      row.servo = sj->servo.name;
      row.stall_torque = sj->joint_stall_torque();
      row.margin = 1.0 - best_t / row.stall_torque;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace armkit
