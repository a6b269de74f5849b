#include "grasp/link_stop.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace teleop::grasp {
namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// The independent variable that drives joint `j` (through its mimic rules), -1 if fixed.
int VariableOf(const urdf::HandModel& model, int j) {
  for (size_t hops = 0; j >= 0 && hops <= model.joints().size(); ++hops) {
    const urdf::Joint& joint = model.joints()[static_cast<size_t>(j)];
    if (joint.independent_index >= 0) return joint.independent_index;
    if (!joint.mimic) return -1;
    j = joint.mimic->source;
  }
  return -1;
}

// The independent variables on the path from the root to link `link`.
std::vector<int> VariablesMoving(const urdf::HandModel& model, int link) {
  std::vector<int> out;
  for (size_t hops = 0; link >= 0 && hops <= model.links().size(); ++hops) {
    const int j = model.links()[static_cast<size_t>(link)].parent_joint;
    if (j < 0) break;
    const int v = VariableOf(model, j);
    if (v >= 0) out.push_back(v);
    link = model.joints()[static_cast<size_t>(j)].parent_link;
  }
  return out;
}

}  // namespace

LinkStop::LinkStop(const urdf::HandModel& model, std::shared_ptr<const HandCollision> hand,
                   std::vector<Object> objects, double margin_m, LinkStopOptions options)
    : model_(model),
      finder_(std::move(hand), std::move(objects), margin_m),
      margin_m_(margin_m),
      options_(options) {
  if (options_.bisection_steps < 1 || options_.bisection_steps > 30)
    throw std::invalid_argument("link stop: bisection_steps must be in 1..30");
  const int n = static_cast<int>(model_.independent_joints().size());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<std::vector<int>> moving(model_.links().size());
  for (size_t l = 0; l < model_.links().size(); ++l) {
    moving[l] = VariablesMoving(model_, static_cast<int>(l));
    for (size_t k = 1; k < moving[l].size(); ++k)
      parent[Find(parent, moving[l][k])] = Find(parent, moving[l][0]);
  }
  std::vector<int> group_of_root(static_cast<size_t>(n), -1);
  int groups = 0;
  group_of_variable_.resize(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    int& g = group_of_root[static_cast<size_t>(Find(parent, v))];
    if (g < 0) g = groups++;
    group_of_variable_[static_cast<size_t>(v)] = g;
  }
  group_links_.assign(static_cast<size_t>(groups), std::vector<char>(model_.links().size(), 0));
  for (size_t l = 0; l < model_.links().size(); ++l) {
    if (moving[l].empty()) continue;
    group_links_[static_cast<size_t>(group_of_variable_[static_cast<size_t>(moving[l][0])])][l] = 1;
  }
}

double LinkStop::GroupDepth(int group, const Eigen::VectorXd& q, const ReachFunction& reach) const {
  const Eigen::VectorXd pose = reach ? reach(q) : q;
  const std::vector<double> depth = finder_.LinkDepths(
      model_.LinkPosesInRoot(model_.FullPositions(pose)), group_links_[static_cast<size_t>(group)]);
  return *std::max_element(depth.begin(), depth.end());
}

LinkStopResult LinkStop::Apply(const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                               const ReachFunction& reach) const {
  const auto n = static_cast<Eigen::Index>(group_of_variable_.size());
  if (from.size() != n || to.size() != n)
    throw std::invalid_argument("link stop: " + std::to_string(from.size()) + " and " +
                                std::to_string(to.size()) + " positions for " + std::to_string(n) +
                                " independent joints");
  LinkStopResult result;
  result.positions = to;
  result.fraction.assign(model_.fingers().size(), 1.0);
  if (finder_.objects().empty() || n == 0) return result;

  // The whole target first, one check for every group: most frames end here.
  std::vector<char> all(model_.links().size(), 0);
  for (const auto& links : group_links_)
    for (size_t l = 0; l < links.size(); ++l) all[l] = all[l] || links[l];
  const Eigen::VectorXd target = reach ? reach(to) : to;
  const std::vector<double> depth =
      finder_.LinkDepths(model_.LinkPosesInRoot(model_.FullPositions(target)), all);
  result.poses_checked = 1;

  std::vector<double> kept(group_links_.size(), 1.0);
  for (size_t g = 0; g < group_links_.size(); ++g) {
    double at_target = -std::numeric_limits<double>::infinity();
    for (size_t l = 0; l < depth.size(); ++l)
      if (group_links_[g][l]) at_target = std::max(at_target, depth[l]);
    if (at_target <= margin_m_) continue;
    // The pose with this group's joints a fraction t of the way from `from` to `to`.
    Eigen::VectorXd q = result.positions;
    const auto at = [&](double t) -> const Eigen::VectorXd& {
      for (Eigen::Index v = 0; v < n; ++v)
        if (group_of_variable_[static_cast<size_t>(v)] == static_cast<int>(g))
          q[v] = from[v] + t * (to[v] - from[v]);
      return q;
    };
    const double allowed = std::max(margin_m_, GroupDepth(static_cast<int>(g), at(0.0), reach));
    ++result.poses_checked;
    if (at_target <= allowed) continue;
    double lo = 0.0, hi = 1.0;
    for (int step = 0; step < options_.bisection_steps; ++step) {
      const double mid = 0.5 * (lo + hi);
      (GroupDepth(static_cast<int>(g), at(mid), reach) <= allowed ? lo : hi) = mid;
      ++result.poses_checked;
    }
    result.positions = at(lo);
    kept[g] = lo;
  }
  for (size_t f = 0; f < model_.fingers().size(); ++f) {
    const std::vector<int>& variables = model_.fingers()[f].variables;
    if (!variables.empty())
      result.fraction[f] = kept[static_cast<size_t>(group_of_variable_[variables[0]])];
  }
  return result;
}

}  // namespace teleop::grasp
