// FastSLAM's persistent structures: a landmark's EKF (SlamLandmark), the copy-on-write map
// every particle holds (SlamMap, a 16-ary trie keyed by id) and the particles' shared path tree
// (SlamPathNode).
//
//   SlamMap m;  m.set(landmark);           // copies only the root-to-leaf path it changes
//   SlamMap copy = m;                      // one pointer: resampling never copies a whole map
//   const SlamLandmark* l = m.find(id);    // nullptr when absent
//   SlamPath p = std::make_shared<const SlamPathNode>(t, pose, parent);
//   std::vector<TimedPose> poses = slamPathPoses(p);   // oldest first
//
// Nodes are immutable and shared between particles; updating one landmark costs log16 M new
// nodes. Dead path branches are freed iteratively (no deep recursion).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "monoscope/dataset.h"  // TimedPose
#include "monoscope/geometry.h"

namespace monoscope {

// One landmark's EKF.
struct SlamLandmark {
  int id = -1;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();      // world (m); z = 0 for 2-D logs
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();   // m^2
  int observations = 0;
  std::vector<float> descriptor;                       // optional
};

// The persistent copy-on-write map: a 16-ary trie keyed by id (>= 0). A value type whose copy
// is one pointer; set() returns nothing but replaces only the nodes on one root-to-leaf path.
class SlamMap {
 public:
  static constexpr int kBits = 4;
  static constexpr int kFan = 1 << kBits;
  struct Node;
  using NodePtr = std::shared_ptr<const Node>;
  struct Node {
    std::array<NodePtr, kFan> child;               // inner nodes
    std::shared_ptr<const SlamLandmark> leaf;      // level-0 nodes
  };

  std::size_t size() const { return size_; }
  int depth() const { return depth_; }
  const SlamLandmark* find(int id) const;
  // Inserts or replaces landmark l (l.id >= 0).
  void set(const SlamLandmark& l);
  // Every landmark, by increasing id.
  void forEach(const std::function<void(const SlamLandmark&)>& f) const;
  // A map with the same content and no node shared with this one (the benchmark's naive peer).
  SlamMap deepCopy() const;
  const Node* root() const { return root_.get(); }

 private:
  NodePtr root_;
  int depth_ = 0;  // levels above the leaves; capacity 16^(depth+1)
  std::size_t size_ = 0;
};

// One node of the particles' shared path tree.
struct SlamPathNode {
  double t = 0.0;
  Pose2 pose;
  mutable std::shared_ptr<const SlamPathNode> parent;  // mutable only for iterative release
  SlamPathNode(double t_, const Pose2& p, std::shared_ptr<const SlamPathNode> par)
      : t(t_), pose(p), parent(std::move(par)) {}
  ~SlamPathNode();
};
using SlamPath = std::shared_ptr<const SlamPathNode>;
// The path ending at node, oldest first.
std::vector<TimedPose> slamPathPoses(const SlamPath& node);

}  // namespace monoscope
