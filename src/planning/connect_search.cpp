#include "connect_search.hpp"

// OMPL 1.5.2's GNAT header uses std::cout without including <iostream>.
#include <iostream>
// clang-format off
#include <ompl/datastructures/NearestNeighborsGNATNoThreadSafety.h>
// clang-format on

#include <algorithm>
#include <cmath>

#include "armkit/core/random.hpp"

namespace armkit::planning_detail {

struct ConnectSearch::Tree {
  std::vector<double> q;       // dim values per node
  std::vector<int> parent;     // -1 for a root
  std::vector<double> domain;  // a node extends towards samples this close
  std::unique_ptr<ompl::NearestNeighborsGNATNoThreadSafety<int>> nn;  // null while scanned
  mutable const double* query = nullptr;  // the state node index -1 stands for in `nn`

  [[nodiscard]] const double* at(int i, int dim) const {
    return i < 0 ? query : q.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(dim);
  }
  [[nodiscard]] int size() const { return static_cast<int>(parent.size()); }
};

ConnectSearch::ConnectSearch(int dim, std::vector<double> lower, std::vector<double> upper,
                             StateCheck valid, SegmentCheck segment)
    : dim_(dim),
      lower_(std::move(lower)),
      upper_(std::move(upper)),
      valid_(std::move(valid)),
      segment_(std::move(segment)),
      step_(static_cast<std::size_t>(dim)) {
  for (auto& t : trees_) t = std::make_unique<Tree>();
}

ConnectSearch::~ConnectSearch() = default;

double ConnectSearch::distance(const double* a, const double* b) const {
  double s = 0.0;
  for (int i = 0; i < dim_; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

int ConnectSearch::nearest(const Tree& tree, const double* q) const {
  if (tree.nn) {
    tree.query = q;
    return tree.nn->nearest(-1);
  }
  int best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  const double* p = tree.q.data();
  for (int k = 0; k < tree.size(); ++k, p += dim_) {
    double d2 = 0.0;
    for (int i = 0; i < dim_ && d2 < best_d2; ++i) d2 += (p[i] - q[i]) * (p[i] - q[i]);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = k;
    }
  }
  return best;
}

void ConnectSearch::add_node(Tree& tree, const double* q, int parent) {
  const int id = tree.size();
  tree.q.insert(tree.q.end(), q, q + dim_);
  tree.parent.push_back(parent);
  tree.domain.push_back(std::numeric_limits<double>::infinity());
  if (tree.nn) {
    tree.nn->add(id);
  } else if (tree.size() > settings_.scanned_nodes) {
    tree.nn = std::make_unique<ompl::NearestNeighborsGNATNoThreadSafety<int>>();
    Tree* t = &tree;
    tree.nn->setDistanceFunction(
        [this, t](const int& a, const int& b) { return distance(t->at(a, dim_), t->at(b, dim_)); });
    std::vector<int> ids(static_cast<std::size_t>(tree.size()));
    for (int k = 0; k < tree.size(); ++k) ids[static_cast<std::size_t>(k)] = k;
    tree.nn->add(ids);
  }
}

ConnectSearch::Step ConnectSearch::extend(Tree& tree, bool start_tree, const double* target,
                                          bool target_free, bool random_target) {
  const int n = nearest(tree, target);
  const double* from = tree.at(n, dim_);
  const double d = distance(from, target);
  if (random_target && d > tree.domain[static_cast<std::size_t>(n)]) return Step::kRejected;
  const bool reaches = d <= settings_.range;
  const double t = reaches ? 1.0 : settings_.range / d;
  for (int i = 0; i < dim_; ++i)
    step_[static_cast<std::size_t>(i)] = reaches ? target[i] : from[i] + t * (target[i] - from[i]);
  const bool end_free = (reaches && target_free) || valid_(step_.data());
  const bool free =
      end_free && (start_tree ? segment_(from, step_.data()) : segment_(step_.data(), from));
  if (!free) {
    if (random_target && settings_.domain_radius > 0.0)
      tree.domain[static_cast<std::size_t>(n)] =
          std::min(tree.domain[static_cast<std::size_t>(n)], settings_.domain_radius);
    return Step::kTrapped;
  }
  add_node(tree, step_.data(), n);
  return reaches ? Step::kReached : Step::kAdvanced;
}

std::vector<std::vector<double>> ConnectSearch::solve(const std::vector<double>& start,
                                                      const std::vector<std::vector<double>>& goals,
                                                      const ConnectSearchSettings& settings,
                                                      const std::function<bool()>& stop,
                                                      std::uint64_t& iterations) {
  settings_ = settings;
  for (auto& t : trees_) {
    t->nn.reset();
    t->q.clear();
    t->parent.clear();
    t->domain.clear();
  }
  add_node(*trees_[0], start.data(), -1);
  for (const auto& g : goals) add_node(*trees_[1], g.data(), -1);
  if (goals.empty()) return {};

  SplitMix64 rng{settings.seed};
  std::vector<double> sample(static_cast<std::size_t>(dim_));
  int grow = 0;  // the tree that extends towards the sample; the other one connects
  while (!stop()) {
    ++iterations;
    for (int i = 0; i < dim_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      sample[u] = lower_[u] + (upper_[u] - lower_[u]) * rng.uniform();
    }
    Tree& a = *trees_[grow];
    Tree& b = *trees_[1 - grow];
    const Step s = extend(a, grow == 0, sample.data(), false, true);
    if (s == Step::kAdvanced || s == Step::kReached) {
      const int joint = a.size() - 1;
      Step c = Step::kAdvanced;
      while (c == Step::kAdvanced) c = extend(b, grow != 0, a.at(joint, dim_), true, false);
      if (c == Step::kReached) {
        // The start tree's branch to the meeting state, then the goal tree's branch from it.
        const Tree& st = *trees_[0];
        const Tree& gt = *trees_[1];
        const int s_end = grow == 0 ? joint : st.size() - 1;
        const int g_end = grow == 0 ? gt.size() - 1 : joint;
        std::vector<std::vector<double>> path;
        for (int i = s_end; i >= 0; i = st.parent[static_cast<std::size_t>(i)])
          path.emplace_back(st.at(i, dim_), st.at(i, dim_) + dim_);
        std::reverse(path.begin(), path.end());
        // The meeting state is in both trees: the goal tree's branch starts after it.
        for (int i = gt.parent[static_cast<std::size_t>(g_end)]; i >= 0;
             i = gt.parent[static_cast<std::size_t>(i)])
          path.emplace_back(gt.at(i, dim_), gt.at(i, dim_) + dim_);
        return path;
      }
    }
    // Balanced: the smaller tree extends next. A tree in a pocket stays small, so it gets the
    // samples it needs to find the way out instead of half of them.
    grow = trees_[0]->size() <= trees_[1]->size() ? 0 : 1;
  }
  return {};
}

int ConnectSearch::tree_size(int tree) const {
  return trees_[tree]->size();
}

const double* ConnectSearch::node(int tree, int i) const {
  return trees_[tree]->at(i, dim_);
}

int ConnectSearch::parent(int tree, int i) const {
  return trees_[tree]->parent[static_cast<std::size_t>(i)];
}

}  // namespace armkit::planning_detail
