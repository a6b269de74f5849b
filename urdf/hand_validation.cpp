#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

[[noreturn]] void Fail(const std::string& message) { throw std::runtime_error(message); }

}  // namespace

void HandModel::Finalize(const std::vector<std::string>& mimic_sources,
                         const std::vector<FingerSpec>& fingers) {
  ResolveMimics(mimic_sources);
  independent_.clear();
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    Joint& joint = joints_[j];
    joint.independent_index = -1;
    if (joint.type == JointType::kFixed || joint.mimic) continue;
    joint.independent_index = static_cast<int>(independent_.size());
    independent_.push_back(static_cast<int>(j));
  }
  ResolveJointOrder();
  ResolveBounds();
  ResolveFingers(fingers);
}

void HandModel::ResolveMimics(const std::vector<std::string>& mimic_sources) {
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    if (mimic_sources[j].empty()) continue;
    Joint& joint = joints_[j];
    if (joint.type == JointType::kFixed) {
      Fail("fixed joint '" + joint.name + "' has a <mimic>; only moving joints can mimic");
    }
    const int source = JointIndex(mimic_sources[j]);
    if (source < 0) {
      Fail("joint '" + joint.name + "' mimics unknown joint '" + mimic_sources[j] + "'");
    }
    joint.mimic->source = source;
  }
  // Order mimic joints so that every source is computed before its followers; detect cycles.
  mimic_order_.clear();
  std::vector<int> state(joints_.size(), 0);  // 0 unvisited, 1 on the current path, 2 done
  for (std::size_t start = 0; start < joints_.size(); ++start) {
    std::vector<int> path;
    int j = static_cast<int>(start);
    while (joints_[j].mimic && state[j] == 0) {
      state[j] = 1;
      path.push_back(j);
      j = joints_[j].mimic->source;
    }
    if (joints_[j].mimic && state[j] == 1) {
      std::string cycle;
      auto first = std::find(path.begin(), path.end(), j);
      for (auto it = first; it != path.end(); ++it) cycle += "'" + joints_[*it].name + "' -> ";
      Fail("mimic cycle: " + cycle + "'" + joints_[j].name + "'");
    }
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      state[*it] = 2;
      mimic_order_.push_back(*it);
    }
  }
}

std::vector<std::string> HandModel::LeafLinks() const {
  std::vector<bool> parent(links_.size(), false);
  for (const Joint& joint : joints_) parent[static_cast<std::size_t>(joint.parent_link)] = true;
  std::vector<std::string> leaves;
  for (std::size_t l = 0; l < links_.size(); ++l) {
    if (!parent[l] && links_[l].parent_joint >= 0) leaves.push_back(links_[l].name);
  }
  return leaves;
}

void HandModel::ResolveJointOrder() {
  joint_order_.clear();
  std::vector<int> frontier = {root_link_};
  while (!frontier.empty()) {
    const int link = frontier.back();
    frontier.pop_back();
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      if (joints_[j].parent_link != link) continue;
      joint_order_.push_back(static_cast<int>(j));
      frontier.push_back(joints_[j].child_link);
    }
  }
  if (joint_order_.size() != joints_.size()) {
    Fail("the joints do not form one tree from the root link '" + links_[root_link_].name + "'");
  }
}

void HandModel::ResolveFingers(const std::vector<FingerSpec>& specs) {
  if (specs.empty()) Fail("the finger table is empty");
  fingers_.clear();
  chain_columns_.clear();
  std::set<std::string> names;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const FingerSpec& spec = specs[i];
    if (spec.name.empty()) {
      Fail("finger table entry " + std::to_string(i) + " has an empty finger name");
    }
    if (!names.insert(spec.name).second) {
      Fail("finger '" + spec.name + "' appears twice in the finger table");
    }
    if (spec.tip_link.empty()) Fail("finger '" + spec.name + "' has an empty tip link");
    Finger finger;
    finger.name = spec.name;
    finger.tip_link = LinkIndex(spec.tip_link);
    if (!spec.tip_offset.allFinite())
      Fail("finger '" + spec.name + "' has a tip offset that is not finite");
    finger.tip_offset = spec.tip_offset;
    if (finger.tip_link < 0) {
      std::string leaves;
      for (const std::string& leaf : LeafLinks()) leaves += (leaves.empty() ? "" : ", ") + leaf;
      throw FingerTableError(
          "configuration fingers." + spec.name + ".tip_link: '" + spec.tip_link +
              "' is not a link of the URDF '" + name_ +
              "' (the finger table is wrong, not the URDF); its leaf links: " + leaves,
          LeafLinks());
    }
    for (int link = finger.tip_link; links_[link].parent_joint >= 0;) {
      const int j = links_[link].parent_joint;
      finger.chain.push_back(j);
      link = joints_[j].parent_link;
    }
    std::reverse(finger.chain.begin(), finger.chain.end());
    std::vector<ChainColumn> columns(finger.chain.size());
    for (std::size_t k = 0; k < finger.chain.size(); ++k) {
      int source = finger.chain[k];
      if (joints_[source].type == JointType::kFixed) continue;
      double multiplier = 1.0;
      while (joints_[source].mimic) {
        multiplier *= joints_[source].mimic->multiplier;
        source = joints_[source].mimic->source;
      }
      if (joints_[source].independent_index >= 0) {
        finger.variables.push_back(joints_[source].independent_index);
        columns[k] = ChainColumn{joints_[source].independent_index, multiplier};
      }
    }
    std::sort(finger.variables.begin(), finger.variables.end());
    finger.variables.erase(std::unique(finger.variables.begin(), finger.variables.end()),
                           finger.variables.end());
    for (ChainColumn& column : columns) {
      if (column.column < 0) continue;
      column.column = static_cast<int>(
          std::lower_bound(finger.variables.begin(), finger.variables.end(), column.column) -
          finger.variables.begin());
    }
    if (finger.variables.empty()) {
      throw FingerTableError("configuration fingers." + spec.name + ".tip_link: '" + spec.tip_link +
                                 "' is not moved by any joint on its chain from the root link '" +
                                 links_[root_link_].name + "'",
                             LeafLinks());
    }
    fingers_.push_back(std::move(finger));
    chain_columns_.push_back(std::move(columns));
  }
}

}  // namespace teleop::urdf
