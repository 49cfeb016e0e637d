// FastSLAM's runner: the synthetic bearing log mapped (FastSLAM 1.0 and 2.0, ids dropped,
// islands, per-particle candidates), determinism, snapshot/restore through a Session, and the
// CLI. The filter's parts are in test_slam.cpp, the MRCLAM numbers in test_slam_mrclam.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/localization.h"
#include "monoscope/session.h"
#include "monoscope/slam.h"
#include "monoscope/slam_evaluation.h"
#include "monoscope/slam_io.h"
#include "test_support.h"
#include "slam_test_support.h"

using namespace monoscope;


using namespace slam_test;

TEST(SlamRunner, PerParticleCandidatesMapRepeatAndStepBack) {
  const auto d = shortLog();
  const ParamSet p = perParticleParams(1);
  SlamRunner a(*d, p), b(*d, p);
  expectRepeatsAndMaps(*d, runSlam(a), runSlam(b));
  const StepBack steps = stepBack(*d, p, 50, 120);
  const auto* f50 = dynamic_cast<const SlamFrameResult*>(steps.first.get());
  ASSERT_NE(f50, nullptr);
  const std::vector<Pose2> parts = f50->particles;
  const std::size_t cands = f50->candidate_count;
  const auto* back = dynamic_cast<const SlamFrameResult*>(steps.back.get());
  const auto* g = dynamic_cast<const SlamFrameResult*>(steps.again.get());
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->particles, parts);
  EXPECT_EQ(g->candidate_count, cands);
  ASSERT_NE(back, nullptr);
  EXPECT_EQ(back->particles, parts);
}

TEST(SlamRunner, DemoLogMapsAndBeatsDeadReckoning) {
  SyntheticLogOptions so;
  auto d = makeSyntheticBearingLog(so);
  SlamRunner r(*d, demoParams());
  const SlamRunSummary s = runSlam(r);
  EXPECT_EQ(s.frames, d->size());
  EXPECT_EQ(s.map.size(), d->landmarks()->size());
  EXPECT_EQ(s.best_path.size(), d->size());
  const auto eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
  std::vector<TimedPose> odo = d->odometryTrack();
  const auto eo = evaluateTrajectory(d->groundTruthTrack(), odo);
  std::printf("demo: best ATE %.3f m, dead reckoning %.3f m\n", eb.ate_aligned_m.rmse,
              eo.ate_aligned_m.rmse);
  EXPECT_LT(eb.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse);
  auto e = landmarkErrors(s.map, *d->landmarks(), eb.align_rotation_rad, eb.align_translation_m);
  std::sort(e.begin(), e.end());
  EXPECT_LT(e[e.size() / 2], 1.0);
}

// FastSLAM 2.0's measurement-informed proposal needs far fewer particles than 1.0's motion
// proposal: with 3 particles over 5 seeds its mean ATE is at most 0.8 of 1.0's (measured: 0.155
// against 0.319 m), and it is deterministic. (With 10 particles and these alphas the two are
// alike, 0.126 against 0.119 m: the proposal pays when particles are scarce.)
TEST(SlamRunner, FastSlam2BeatsFastSlam1WithFewParticles) {
  SyntheticLogOptions so;
  auto d = makeSyntheticBearingLog(so);
  double sum1 = 0.0, sum2 = 0.0;
  for (int seed = 42; seed < 47; ++seed) {
    ParamSet p = demoParams(3);
    p.setOrThrow("seed", static_cast<double>(seed));
    SlamRunner r1(*d, p);
    const double a1 = evaluateTrajectory(d->groundTruthTrack(), runSlam(r1).best_path).ate_aligned_m.rmse;
    p.setOrThrow("slam_proposal", std::string("fastslam2"));
    SlamRunner r2(*d, p);
    const double a2 = evaluateTrajectory(d->groundTruthTrack(), runSlam(r2).best_path).ate_aligned_m.rmse;
    std::printf("seed %d, 3 particles: ATE fastslam1 %.3f m, fastslam2 %.3f m\n", seed, a1, a2);
    sum1 += a1;
    sum2 += a2;
  }
  EXPECT_LT(sum2, 0.8 * sum1);
  ParamSet p = demoParams(3);
  p.setOrThrow("slam_proposal", std::string("fastslam2"));
  SlamRunner a(*d, p), b(*d, p);
  const auto sa = runSlam(a), sb = runSlam(b);
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k) EXPECT_EQ(sa.best_path[k].pose, sb.best_path[k].pose);
}

// Ids dropped: each particle associates the bearings by the Hungarian method, clutter included.
TEST(SlamRunner, IdsDroppedHungarianMapsTheDemoLogWithClutter) {
  SyntheticLogOptions so;
  so.clutter = 1;  // one spurious bearing per frame
  auto d = makeSyntheticBearingLog(so);
  ParamSet p = demoParams();
  p.setOrThrow("slam_association", std::string("hungarian"));
  SlamRunner r(*d, p);
  const SlamRunSummary s = runSlam(r);
  const auto eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
  const auto eo = evaluateTrajectory(d->groundTruthTrack(), d->odometryTrack());
  auto e = landmarkErrorsNearest(s.map, *d->landmarks(), eb.align_rotation_rad, eb.align_translation_m);
  std::sort(e.begin(), e.end());
  std::vector<double> tr;  // each true landmark: its nearest mapped one
  for (const Landmark& t : d->landmarks()->landmarks) {
    double b = 1e9;
    for (const SlamLandmark& l : s.map) {
      const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), eb.align_rotation_rad, eb.align_translation_m);
      b = std::min(b, std::hypot(a.x - t.position.x(), a.y - t.position.y()));
    }
    tr.push_back(b);
  }
  std::sort(tr.begin(), tr.end());
  std::printf("ids dropped, 1 clutter bearing per frame: best ATE %.3f m (dead reckoning %.3f m), "
              "%zu landmarks mapped (%zu true); median error to the nearest true one %.3f m; each "
              "true one to its nearest mapped one: median %.3f m, max %.3f m\n",
              eb.ate_aligned_m.rmse, eo.ate_aligned_m.rmse, s.map.size(), d->landmarks()->size(),
              e.empty() ? -1.0 : e[e.size() / 2], tr[tr.size() / 2], tr.back());
  // What holds (measured 0.047 against 0.504 m; 45 landmarks for 12 true: clutter converts into
  // spurious landmarks, docs/slam.md): the path beats dead reckoning and every true landmark
  // has a mapped one within 1.5 m, half of them within 0.3 m.
  EXPECT_LT(eb.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse);
  EXPECT_LT(tr[tr.size() / 2], 0.3);
  EXPECT_LT(tr.back(), 1.5);
  // fastslam2 needs ids: refused with the rule named.
  p.setOrThrow("slam_proposal", std::string("fastslam2"));
  try {
    SlamRunner bad(*d, p);
    ADD_FAILURE() << "accepted fastslam2 with ids dropped";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("slam_proposal"), std::string::npos) << err.what();
  }
}

TEST(SlamRunner, SameSeedSameBitsOtherSeedDiffers) {
  SyntheticLogOptions so;
  auto d = makeSyntheticBearingLog(so);
  ParamSet p = demoParams(50);
  SlamRunner a(*d, p), b(*d, p);
  const auto sa = runSlam(a), sb = runSlam(b);
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k) {
    EXPECT_EQ(sa.best_path[k].pose, sb.best_path[k].pose);
    EXPECT_EQ(sa.mean_track[k].pose, sb.mean_track[k].pose);
  }
  ASSERT_EQ(sa.map.size(), sb.map.size());
  for (std::size_t i = 0; i < sa.map.size(); ++i) {
    EXPECT_EQ(sa.map[i].mean, sb.map[i].mean);
    EXPECT_EQ(sa.map[i].cov, sb.map[i].cov);
  }
  p.setOrThrow("seed", 43.0);
  SlamRunner c(*d, p);
  const auto sc = runSlam(c);
  EXPECT_NE(sc.mean_track.back().pose, sa.mean_track.back().pose);
}

// A frame's island_log_evidence and the metrics the GUI's islands chart reads from it: one
// entry per island whose mixture (prior mass 1 / K each) is log_evidence; best_island; each
// island's log Bayes factor against the leader (the leader's 0); the leader's margin over the
// runner-up. Without islands: log_evidence alone and none of those metrics.
void expectIslandMetrics(const SlamFrameResult& r, std::size_t K) {
  const auto& ev = r.island_log_evidence;
  ASSERT_EQ(ev.size(), K) << "frame " << r.frame;
  auto metric = [&](const std::string& name) -> std::optional<double> {
    for (const auto& [n, v] : r.metrics)
      if (n == name) return v;
    return std::nullopt;
  };
  if (K == 1) {
    EXPECT_EQ(ev[0], r.log_evidence);
    EXPECT_FALSE(metric("best_island"));
    EXPECT_FALSE(metric("island_margin"));
    EXPECT_FALSE(metric("island_bf_0"));
    return;
  }
  std::vector<double> sorted = ev;
  std::sort(sorted.rbegin(), sorted.rend());
  double mix = 0.0;
  for (double e : ev) mix += std::exp(e - sorted[0]) / static_cast<double>(K);
  EXPECT_NEAR(sorted[0] + std::log(mix), r.log_evidence, 1e-9 * (1.0 + std::abs(r.log_evidence)))
      << "frame " << r.frame;
  ASSERT_TRUE(metric("best_island")) << "frame " << r.frame;
  EXPECT_EQ(*metric("best_island"), static_cast<double>(r.best_island));
  ASSERT_TRUE(metric("island_margin"));
  EXPECT_EQ(*metric("island_margin"), sorted[0] - sorted[1]);
  for (std::size_t k = 0; k < K; ++k) {
    const auto bf = metric("island_bf_" + std::to_string(k));
    ASSERT_TRUE(bf) << k;
    EXPECT_EQ(*bf, ev[k] - sorted[0]);
  }
  EXPECT_FALSE(metric("island_bf_" + std::to_string(K)));
}

// Islands on the synthetic log: the run maps and beats dead reckoning, repeats bit for bit, and
// the frame result names the best particle's island and carries each island's evidence.
TEST(SlamRunner, IslandsMapRepeatAndNameTheBestIsland) {
  const auto d = shortLog();
  const ParamSet p = perParticleParams(4);
  SlamRunner a(*d, p), b(*d, p);
  std::vector<std::size_t> islands;
  std::vector<double> evidence;
  const auto sa = runSlam(a, slam_test::eachFrame([&](const SlamFrameResult& r) {
    islands.push_back(r.best_island);
    evidence.push_back(r.log_evidence);
    EXPECT_EQ(r.best_island, a.filter().islandOf(r.best));
    expectIslandMetrics(r, 4);
  }));
  expectRepeatsAndMaps(*d, sa, runSlam(b));
  EXPECT_LT(*std::max_element(islands.begin(), islands.end()), 4u);
  EXPECT_TRUE(std::isfinite(evidence.back()));
  EXPECT_NE(evidence.back(), 0.0);
  const auto ev = a.filter().islandLogEvidence();
  ASSERT_EQ(ev.size(), 4u);
  // The whole filter's evidence is the mixture of the islands', each with prior mass 1/4.
  double m = *std::max_element(ev.begin(), ev.end()), sum = 0.0;
  for (double e : ev) sum += 0.25 * std::exp(e - m);
  EXPECT_NEAR(a.filter().state().log_evidence, m + std::log(sum), 1e-6);
}

TEST(SlamRunner, SessionStepsBackExactly) {
  SyntheticLogOptions so;
  so.duration_s = 40;
  auto d = makeSyntheticBearingLog(so);
  const ParamSet p = demoParams(30);
  const StepBack sb = stepBack(*d, p, 60, 150);
  ASSERT_NE(sb.first, nullptr);
  const auto* f60 = dynamic_cast<const SlamFrameResult*>(sb.first.get());
  ASSERT_NE(f60, nullptr);
  EXPECT_GT(f60->landmark_count + f60->candidate_count, 0u);
  const Pose2 e60 = f60->estimate;
  const std::vector<Pose2> parts = f60->particles;
  // The fresh session recomputed frame 60 from a snapshot.
  const auto* g = dynamic_cast<const SlamFrameResult*>(sb.again.get());
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->estimate, e60);
  EXPECT_EQ(g->particles, parts);
  EXPECT_EQ(dynamic_cast<const SlamFrameResult*>(sb.back.get())->estimate, e60);
  // Stepping out of order is refused with a clear error.
  SlamRunner r(*d, p);
  EXPECT_THROW(r.step(3), Error);
  {
    struct Other : FilterState {
      std::size_t bytes() const override { return 0; }
    } other;
    EXPECT_THROW(r.restore(other), Error);
  }
}

TEST(SlamRunner, RefusesLogsWithoutBearings) {
  MemoryDataset d;
  Frame f;
  f.t = 0;
  d.frames.push_back(f);
  d.info_.name = "no-bearings";
  d.finalize();
  EXPECT_THROW(SlamRunner(d, ParamSet()), Error);
}

// 100 particles sharing maps of 10^4 landmarks, each particle then updating its own landmarks
// over 50 frames with resampling: resident memory grows by far less than 200 MB.
TEST(SlamRunner, OneIslandHasNoIslandMetrics) {
  const auto d = shortLog();
  SlamRunner a(*d, perParticleParams(1));
  for (int k = 0; k < 50 && !a.done(); ++k) expectIslandMetrics(a.stepNext(), 1);
}

// With islands the CLI writes islands.csv: the best island and each island's log evidence per
// frame, the last row the evidence the summary line prints. Times keep their fractions on a log
// stamped in Unix seconds (as MRCLAM is), in islands.csv, frames.csv and localize's outputs.
TEST(SlamCli, IslandsCsvAndTimesInUnixSeconds) {
  auto d = shortLog();
  const double t0 = 1248444189.0;
  for (auto& f : d->frames) {
    f.t += t0;
    for (auto& b : f.bearings) b.t += t0;
  }
  for (auto& g : d->ground_truth_track) g.t += t0;
  d->finalize();
  const std::string log = test::tempDir("slam_unix_log"), dir = test::tempDir("slam_islands_cli");
  writeNativeLog(*d, log);
  const auto r = test::runCommand(test::cliPath() + " slam --dataset " + log +
                                  " --set slam_particles=40 --set slam_candidates=particle"
                                  " --set slam_islands=4 --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::ifstream in(dir + "/islands.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "frame,t,best_island,log_evidence_0,log_evidence_1,log_evidence_2,log_evidence_3");
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) row.push_back(std::stod(c));
    ASSERT_EQ(row.size(), 7u) << line;
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), d->size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_NEAR(rows[k][1], d->frame(k).t, 1e-5) << "frame " << k;
    EXPECT_LT(rows[k][2], 4.0);
  }
  const auto& last = rows.back();
  const auto best = std::max_element(last.begin() + 3, last.end()) - (last.begin() + 3);
  char want[64];
  std::snprintf(want, sizeof want, "(island %td of 4: %.3f)", best, last[3 + best]);
  EXPECT_NE(r.out.find(want), std::string::npos) << r.out << " lacks " << want;
  // Each island's heaviest path. Unless the last frame resampled, the best particle is the
  // heaviest of its island, so that island's path is best.tum.
  std::vector<std::vector<TimedPose>> paths;
  for (int k = 0; k < 4; ++k) {
    paths.push_back(readTrajectory(dir + "/island_" + std::to_string(k) + ".tum"));
    ASSERT_EQ(paths.back().size(), d->size()) << k;
  }
  EXPECT_NE(paths[0].back().pose, paths[1].back().pose);
  const auto bestPath = readTrajectory(dir + "/best.tum");
  const std::string frames = test::readFile(dir + "/frames.csv");
  const std::string lastFrame = frames.substr(frames.rfind('\n', frames.size() - 2) + 1);
  std::vector<std::string> cols;
  std::stringstream fs(lastFrame);
  for (std::string c; std::getline(fs, c, ',');) cols.push_back(c);
  ASSERT_EQ(cols.size(), 21u) << lastFrame;
  std::cerr << "last frame resampled: " << cols[10] << ", best island " << last[2] << "\n";
  if (cols[10] == "0") {
    const auto& mine = paths[static_cast<std::size_t>(last[2])];
    for (std::size_t k = 0; k < mine.size(); ++k) ASSERT_EQ(mine[k].pose, bestPath[k].pose) << k;
    // And its map is map.txt (the files differ in their header line only).
    auto body = [](const std::string& t) { return t.substr(t.find('\n') + 1); };
    const std::string mapTxt = test::readFile(dir + "/map.txt");
    EXPECT_GT(std::count(mapTxt.begin(), mapTxt.end(), '\n'), 10);
    EXPECT_EQ(body(test::readFile(dir + "/island_" + std::to_string(static_cast<int>(last[2])) +
                                  "_map.txt")),
              body(mapTxt));
  }
  for (int k = 0; k < 4; ++k)
    EXPECT_FALSE(test::readFile(dir + "/island_" + std::to_string(k) + "_map.txt").empty()) << k;
  // frames.csv: the same times.
  std::ifstream fr(dir + "/frames.csv");
  std::getline(fr, line);
  for (std::size_t k = 0; k < 3 && std::getline(fr, line); ++k)
    EXPECT_NEAR(std::stod(line.substr(line.find(',') + 1)), d->frame(k).t, 1e-5) << line;
  // localize: trajectory.tum and frames.csv.
  const std::string loc = test::tempDir("localize_unix_cli");
  const auto lr = test::runCommand(test::cliPath() + " localize --dataset " + log +
                                   " --set mcl_particles=500 --out " + loc);
  ASSERT_EQ(lr.exitCode, 0) << lr.err;
  const auto tum = readTrajectory(loc + "/trajectory.tum");
  ASSERT_EQ(tum.size(), d->size());
  EXPECT_NEAR(tum[1].t, d->frame(1).t, 1e-5);
  std::ifstream lf(loc + "/frames.csv");
  std::getline(lf, line);
  std::getline(lf, line);
  std::getline(lf, line);
  EXPECT_NEAR(std::stod(line.substr(line.find(',') + 1)), d->frame(1).t, 1e-5) << line;
}

TEST(SlamCli, DemoWritesOutputs) {
  const std::string dir = test::tempDir("slam_cli");
  const auto r = test::runCommand(test::cliPath() + " slam --demo --set slam_particles=30 "
                                  "--set slam_hyp_max_depth=10 --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("ATE RMSE aligned"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("slam: 100%"), std::string::npos);
  for (const char* f : {"best.tum", "mean.tum", "map.txt", "frames.csv", "params.json"})
    EXPECT_FALSE(test::readFile(dir + "/" + f).empty()) << f;
  EXPECT_EQ(readTrajectory(dir + "/best.tum").size(), readTrajectory(dir + "/mean.tum").size());
  const auto bad = test::runCommand(test::cliPath() + " slam --demo --set slam_hyp_min_depth=9 "
                                    "--out " + dir);
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("slam_hyp_min_depth"), std::string::npos) << bad.err;
  const auto usage = test::runCommand(test::cliPath() + " slam --demo");
  EXPECT_EQ(usage.exitCode, 2);
}


// evaluateSlamRun (what the CLI prints) is the trajectory and landmark evaluation of the run's
// outputs; writeSlamMap writes one line per landmark after its comment.
TEST(SlamEvaluation, RunEvaluationIsTheEvaluationOfItsOutputs) {
  const auto d = shortLog();
  SlamRunner r(*d, perParticleParams(1));
  const SlamRunSummary s = runSlam(r);
  SlamEvaluationInputs in;
  const SlamRunEvaluation ev = evaluateSlamRun(*d, s, in);
  const EvaluationResult eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
  EXPECT_EQ(ev.best.ate_aligned_m.rmse, eb.ate_aligned_m.rmse);
  EXPECT_EQ(ev.mean.ate_aligned_m.rmse,
            evaluateTrajectory(d->groundTruthTrack(), s.mean_track).ate_aligned_m.rmse);
  EXPECT_EQ(ev.reference, SlamRunEvaluation::Reference::TrueMap);
  EXPECT_EQ(ev.map_errors_m, landmarkErrors(s.map, *d->landmarks(), eb.align_rotation_rad,
                                            eb.align_translation_m));
  ASSERT_TRUE(ev.smoothed && s.smoothed);
  EXPECT_FALSE(ev.refined);
  EXPECT_EQ(medianOf({3.0, 1.0, 2.0, 10.0}), 2.5);
  EXPECT_TRUE(std::isnan(medianOf({})));
  std::ostringstream os;
  writeSlamMap(os, "test", s.map);
  const std::string text = os.str();
  EXPECT_EQ(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')), s.map.size() + 1);
  EXPECT_EQ(text.rfind("# monoscope slam map (test)", 0), 0u);
}
