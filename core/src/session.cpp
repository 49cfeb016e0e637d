#include "monoscope/session.h"

#include <algorithm>

#include "monoscope/error.h"

namespace monoscope {

bool SessionOptions::IsValid(std::string* why) const {
  if (snapshot_every < 1) {
    if (why) *why = "SessionOptions::snapshot_every must be >= 1";
    return false;
  }
  if (max_snapshots < 2) {
    if (why) *why = "SessionOptions::max_snapshots must be >= 2";
    return false;
  }
  if (max_cached_results < 1) {
    if (why) *why = "SessionOptions::max_cached_results must be >= 1";
    return false;
  }
  return true;
}

Session::Session(std::unique_ptr<SteppableFilter> filter, const ParamSet& params,
                 SessionOptions options)
    : filter_(std::move(filter)), params_(params), options_(options) {
  std::string why;
  if (!filter_) throw Error("Session: no filter");
  if (!options_.IsValid(&why)) throw Error(why);
  snapshotEvery_ = options_.snapshot_every;
  epochs_.push_back({0, params_});
  filter_->reset(params_);
  snapshots_[0] = filter_->snapshot();
}

const ParamSet& Session::paramsFor(std::size_t frame) const {
  const Epoch* e = &epochs_.front();
  for (const auto& ep : epochs_)
    if (ep.from_frame <= frame) e = &ep;
  return e->params;
}

std::shared_ptr<const FrameResult> Session::result() const { return currentResult_; }

std::shared_ptr<const FrameResult> Session::cached(std::size_t k) const {
  auto it = results_.find(k);
  return it == results_.end() ? nullptr : it->second.first;
}

void Session::cache(std::shared_ptr<const FrameResult> r) {
  const std::size_t k = r->frame;
  auto it = results_.find(k);
  if (it != results_.end()) {
    lru_.erase(it->second.second);
    results_.erase(it);
  }
  lru_.push_front(k);
  results_.emplace(k, std::make_pair(std::move(r), lru_.begin()));
  while (results_.size() > options_.max_cached_results) {
    const std::size_t victim = lru_.back();
    lru_.pop_back();
    results_.erase(victim);
  }
}

void Session::stepOnce() {
  const std::size_t k = static_cast<std::size_t>(current_ + 1);
  // Parameter epochs begin exactly at a frame: switch before processing it.
  for (const auto& ep : epochs_)
    if (ep.from_frame == k && k != 0) filter_->setParams(ep.params);
  auto r = filter_->step(k);
  if (!r) throw Error("Session: the filter returned no result for frame " + std::to_string(k));
  ++framesStepped_;
  if (summaries_.size() <= k) {
    summaries_.resize(k + 1);
    computed_.resize(k + 1, false);
  }
  summaries_[k] = FrameSummary{k, r->time_s, r->has_estimate, r->estimate, r->metrics, r->series(),
                              r->timings_ms};
  computed_[k] = true;
  current_ = static_cast<long>(k);
  currentResult_ = r;
  cache(std::move(r));
  takeSnapshotIfDue();
}

void Session::takeSnapshotIfDue() {
  const std::size_t done = static_cast<std::size_t>(current_ + 1);  // frames processed
  if (done % snapshotEvery_ != 0 || snapshots_.count(done)) return;
  snapshots_[done] = filter_->snapshot();
  thinSnapshots();
}

void Session::thinSnapshots() {
  while (snapshots_.size() > options_.max_snapshots) {
    snapshotEvery_ *= 2;
    for (auto it = snapshots_.begin(); it != snapshots_.end();) {
      if (it->first != 0 && it->first % snapshotEvery_ != 0) it = snapshots_.erase(it);
      else ++it;
    }
  }
}

std::shared_ptr<const FrameResult> Session::seek(std::size_t k, const ProgressCallback& progress) {
  if (k >= frameCount())
    throw Error("Session::seek: frame " + std::to_string(k) + " is past the last frame (" +
                std::to_string(frameCount()) + " frames)");
  if (static_cast<long>(k) == current_) return currentResult_;
  const std::size_t target = k;
  if (static_cast<long>(target) < current_) {
    // Restore the nearest snapshot with state before a frame <= target.
    auto it = snapshots_.upper_bound(target);
    --it;  // snapshots_[0] always exists
    filter_->restore(*it->second);
    filter_->setParams(paramsFor(it->first));
    current_ = static_cast<long>(it->first) - 1;
    currentResult_ = current_ >= 0 ? cached(static_cast<std::size_t>(current_)) : nullptr;
  } else if (static_cast<long>(target) > current_ + 1) {
    // Forward: jump to a later snapshot if one is closer than the current state.
    auto it = snapshots_.upper_bound(target);
    --it;
    if (static_cast<long>(it->first) - 1 > current_) {
      filter_->restore(*it->second);
      filter_->setParams(paramsFor(it->first));
      current_ = static_cast<long>(it->first) - 1;
      currentResult_ = current_ >= 0 ? cached(static_cast<std::size_t>(current_)) : nullptr;
    }
  }
  const std::size_t start = static_cast<std::size_t>(current_ + 1);
  const std::size_t total = target + 1 - start;
  while (current_ < static_cast<long>(target)) {
    if (progress && !progress(static_cast<std::size_t>(current_ + 1) - start, total)) {
      if (!currentResult_ && current_ >= 0)
        currentResult_ = cached(static_cast<std::size_t>(current_));
      return nullptr;
    }
    stepOnce();
  }
  if (progress) progress(total, total);
  return currentResult_;
}

std::size_t Session::computedPrefix() const {
  std::size_t k = 0;
  while (k < computed_.size() && computed_[k]) ++k;
  return k;
}

std::shared_ptr<const FrameResult> Session::next() {
  if (current_ + 1 >= static_cast<long>(frameCount())) return nullptr;
  return seek(static_cast<std::size_t>(current_ + 1));
}

std::shared_ptr<const FrameResult> Session::prev() {
  if (current_ <= 0) return nullptr;
  return seek(static_cast<std::size_t>(current_ - 1));
}

std::size_t Session::frameAtTime(double t) const {
  std::size_t lo = 0, hi = frameCount();
  while (lo < hi) {  // first frame with time > t
    const std::size_t mid = (lo + hi) / 2;
    if (frameTime(mid) <= t) lo = mid + 1;
    else hi = mid;
  }
  return lo == 0 ? 0 : lo - 1;
}

std::vector<FrameSummary> Session::summaries(std::size_t upTo) const {
  std::vector<FrameSummary> out;
  for (std::size_t k = 0; k <= upTo && k < summaries_.size(); ++k)
    if (computed_[k]) out.push_back(summaries_[k]);
  return out;
}

std::vector<std::pair<std::size_t, Pose2>> Session::estimateTrack(std::size_t upTo) const {
  std::vector<std::pair<std::size_t, Pose2>> out;
  for (std::size_t k = 0; k <= upTo && k < summaries_.size(); ++k)
    if (computed_[k] && summaries_[k].has_estimate) out.emplace_back(k, summaries_[k].estimate);
  return out;
}

void Session::invalidateAfter(long frame) {
  const std::size_t keep = static_cast<std::size_t>(frame + 1);
  if (summaries_.size() > keep) {
    summaries_.resize(keep);
    computed_.resize(keep);
  }
  for (auto it = snapshots_.begin(); it != snapshots_.end();) {
    // A snapshot keyed n holds the state after n frames: valid iff n - 1 <= frame.
    if (it->first != 0 && static_cast<long>(it->first) - 1 > frame) it = snapshots_.erase(it);
    else ++it;
  }
  for (auto it = results_.begin(); it != results_.end();) {
    if (static_cast<long>(it->first) > frame) {
      lru_.erase(it->second.second);
      it = results_.erase(it);
    } else {
      ++it;
    }
  }
}

std::shared_ptr<const FrameResult> Session::setParams(const ParamSet& p, Rerun mode,
                                                      const ProgressCallback& progress) {
  std::string why;
  if (!p.validate(&why)) throw Error(why);
  params_ = p;
  if (mode == Rerun::FromCurrentFrame) {
    // Keep everything up to the current frame; the new parameters apply from the next frame.
    const std::size_t from = static_cast<std::size_t>(current_ + 1);
    invalidateAfter(current_);
    epochs_.erase(std::remove_if(epochs_.begin(), epochs_.end(),
                                 [&](const Epoch& e) { return e.from_frame >= from && from != 0; }),
                  epochs_.end());
    if (from == 0) {
      epochs_.assign(1, Epoch{0, p});
      filter_->reset(p);
      snapshots_.clear();
      snapshots_[0] = filter_->snapshot();
    } else {
      epochs_.push_back({from, p});
      filter_->setParams(p);
      // The current state, before frame `from`, under the new parameters.
      snapshots_[from] = filter_->snapshot();
      thinSnapshots();
    }
    return currentResult_;
  }
  // From the start: forget everything and re-run to the current frame.
  const long target = current_;
  epochs_.assign(1, Epoch{0, p});
  snapshots_.clear();
  results_.clear();
  lru_.clear();
  summaries_.clear();
  computed_.clear();
  snapshotEvery_ = options_.snapshot_every;
  filter_->reset(p);
  snapshots_[0] = filter_->snapshot();
  current_ = -1;
  currentResult_ = nullptr;
  if (target < 0) return nullptr;
  return seek(static_cast<std::size_t>(target), progress);
}

Session::Stats Session::stats() const {
  Stats s;
  s.snapshots = snapshots_.size();
  s.snapshot_every = snapshotEvery_;
  for (const auto& [k, st] : snapshots_) s.snapshot_bytes += st->bytes();
  s.cached_results = results_.size();
  s.frames_stepped = framesStepped_;
  return s;
}

}  // namespace monoscope
