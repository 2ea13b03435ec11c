#pragma once
// Private: the armkit configuration's search, a bidirectional RRT-Connect (Kuffner and LaValle,
// 2000) that extends its smaller tree, and whose nodes get a dynamic domain (Yershova et al., 2005)
// once an extension from them towards a sample fails.

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

namespace armkit::planning_detail {

struct ConnectSearchSettings {
  double range = 1.0;  ///< longest tree step, Euclidean (rad)
  /// A node whose extension failed only extends towards samples this close (rad); 0 turns
  /// dynamic domains off. A node near the boundary of free space then no longer draws the
  /// samples of the whole space outside it, most of which it cannot reach.
  double domain_radius = 0.0;
  std::uint64_t seed = 0;
  /// Up to this many nodes, a tree's nearest node is found by a scan; beyond, by OMPL's GNAT,
  /// made then. Most searches end with smaller trees, and a GNAT costs more to make than the
  /// scans it saves there (measured in docs/benchmark-log.md, "Nearest node").
  int scanned_nodes = 128;
};

/// Grows a tree from the start and one from the goals (every goal a root) until they meet.
/// States are group vectors of `dim` values. Checks go through two callbacks:
/// - `valid(q)`: is the state free;
/// - `segment(a, b)`: is the interior of a→b free, both ends known free. Edges are asked in the
///   direction of the path that may use them: start-tree edges parent→child, goal-tree edges
///   child→parent.
class ConnectSearch {
 public:
  using StateCheck = std::function<bool(const double*)>;
  using SegmentCheck = std::function<bool(const double*, const double*)>;

  ConnectSearch(int dim, std::vector<double> lower, std::vector<double> upper, StateCheck valid,
                SegmentCheck segment);
  ~ConnectSearch();
  ConnectSearch(const ConnectSearch&) = delete;
  ConnectSearch& operator=(const ConnectSearch&) = delete;

  /// The path from `start` to one of the goals, or empty when `stop()` (asked once per
  /// iteration) ended the search first. `iterations` counts the iterations run.
  std::vector<std::vector<double>> solve(const std::vector<double>& start,
                                         const std::vector<std::vector<double>>& goals,
                                         const ConnectSearchSettings& settings,
                                         const std::function<bool()>& stop,
                                         std::uint64_t& iterations);

  /// The last search's trees (0: the start tree, 1: the goal tree, whose roots are the goals):
  /// the number of nodes, a node's state (`dim` values) and its parent (-1 for a root).
  [[nodiscard]] int tree_size(int tree) const;
  [[nodiscard]] const double* node(int tree, int i) const;
  [[nodiscard]] int parent(int tree, int i) const;

 private:
  struct Tree;
  enum class Step { kTrapped, kAdvanced, kReached, kRejected };
  Step extend(Tree& tree, bool start_tree, const double* target, bool target_free,
              bool random_target);
  int nearest(const Tree& tree, const double* q) const;
  void add_node(Tree& tree, const double* q, int parent);
  [[nodiscard]] double distance(const double* a, const double* b) const;

  int dim_;
  std::vector<double> lower_, upper_;
  StateCheck valid_;
  SegmentCheck segment_;
  ConnectSearchSettings settings_;
  std::unique_ptr<Tree> trees_[2];
  std::vector<double> step_;  // the state an extension tries
};

}  // namespace armkit::planning_detail
