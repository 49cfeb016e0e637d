// FastSLAM's persistent map and shared path tree (slam_map.h).
#include "monoscope/slam_map.h"

#include <algorithm>
#include <string>

#include "monoscope/error.h"

namespace monoscope {

// ---------------------------------------------------------------- map

const SlamLandmark* SlamMap::find(int id) const {
  if (id < 0 || !root_) return nullptr;
  if (depth_ * kBits < 31 && id >= (1 << (depth_ * kBits))) return nullptr;
  const Node* n = root_.get();
  for (int level = depth_; level >= 1; --level) {
    n = n->child[static_cast<std::size_t>((id >> ((level - 1) * kBits)) & (kFan - 1))].get();
    if (!n) return nullptr;
  }
  return n->leaf.get();
}

namespace {
SlamMap::NodePtr setRec(const SlamMap::Node* n, int level, int id,
                        std::shared_ptr<const SlamLandmark> leaf, bool* added) {
  auto copy = n ? std::make_shared<SlamMap::Node>(*n) : std::make_shared<SlamMap::Node>();
  if (level == 0) {
    *added = !copy->leaf;
    copy->leaf = std::move(leaf);
  } else {
    const auto idx = static_cast<std::size_t>((id >> ((level - 1) * SlamMap::kBits)) &
                                              (SlamMap::kFan - 1));
    copy->child[idx] = setRec(copy->child[idx].get(), level - 1, id, std::move(leaf), added);
  }
  return copy;
}

void forEachRec(const SlamMap::Node* n, int level,
                const std::function<void(const SlamLandmark&)>& f) {
  if (!n) return;
  if (level == 0) {
    if (n->leaf) f(*n->leaf);
    return;
  }
  for (const auto& c : n->child) forEachRec(c.get(), level - 1, f);
}

SlamMap::NodePtr deepRec(const SlamMap::Node* n, int level) {
  if (!n) return nullptr;
  auto copy = std::make_shared<SlamMap::Node>();
  if (level == 0) {
    if (n->leaf) copy->leaf = std::make_shared<SlamLandmark>(*n->leaf);
  } else {
    for (int i = 0; i < SlamMap::kFan; ++i)
      copy->child[static_cast<std::size_t>(i)] =
          deepRec(n->child[static_cast<std::size_t>(i)].get(), level - 1);
  }
  return copy;
}
}  // namespace

void SlamMap::set(const SlamLandmark& l) {
  if (l.id < 0) throw Error("slam map: landmark id must be >= 0, got " + std::to_string(l.id));
  while (depth_ * kBits < 31 && l.id >= (1 << (depth_ * kBits))) {
    if (root_) {
      auto r = std::make_shared<Node>();
      r->child[0] = root_;
      root_ = r;
    }
    ++depth_;
  }
  bool added = false;
  root_ = setRec(root_.get(), depth_, l.id, std::make_shared<const SlamLandmark>(l), &added);
  if (added) ++size_;
}

void SlamMap::forEach(const std::function<void(const SlamLandmark&)>& f) const {
  forEachRec(root_.get(), depth_, f);
}

SlamMap SlamMap::deepCopy() const {
  SlamMap m;
  m.root_ = deepRec(root_.get(), depth_);
  m.depth_ = depth_;
  m.size_ = size_;
  return m;
}

// ---------------------------------------------------------------- paths

SlamPathNode::~SlamPathNode() {
  // Release the chain iteratively: a long unshared history would otherwise recurse once per
  // frame in the shared_ptr destructors.
  auto p = std::move(parent);
  while (p && p.use_count() == 1) {
    auto next = std::move(p->parent);
    p = std::move(next);
  }
}

std::vector<TimedPose> slamPathPoses(const SlamPath& node) {
  std::vector<TimedPose> out;
  for (const SlamPathNode* n = node.get(); n; n = n->parent.get()) out.push_back({n->t, n->pose});
  std::reverse(out.begin(), out.end());
  return out;
}

}  // namespace monoscope
