// monoscope-cli slam: FastSLAM of a bearing-only or camera log (no map given).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>

#include "cli.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/odometry_correction.h"
#include "monoscope/simulator.h"
#include "monoscope/slam.h"
#include "monoscope/slam_evaluation.h"
#include "monoscope/slam_io.h"
#include "monoscope/slam_refine.h"

namespace monoscope::cli {
namespace {

// frames.csv and islands.csv, one row per frame.
struct SlamFrameFiles {
  OutputFile csv, icsv;
  void open(const OutputDir& out, std::size_t islands) {
    csv = openOutput(out / "frames.csv");
    csv << "frame,t,x,y,beta,best_x,best_y,best_beta,n_eff,n_eff_ratio,resampled,observations,"
           "pairs,landmarks,candidates,predict_ms,update_ms,resample_ms,total_ms,log_evidence,"
           "best_island\n";
    // With islands: each island's log evidence per frame (wide: one column per island).
    if (islands > 1) {
      icsv = openOutput(out / "islands.csv");
      icsv << "frame,t,best_island";
      for (std::size_t k = 0; k < islands; ++k) icsv << ",log_evidence_" << k;
      icsv << '\n';
    }
  }
  void add(const SlamFrameResult& r) {
    const Pose2& m = r.estimate;
    csv << r.frame << ',' << LogTime{r.time_s} << ',' << m.x << ',' << m.y << ',' << m.beta << ','
        << r.best_pose.x << ',' << r.best_pose.y << ',' << r.best_pose.beta << ',' << r.n_eff
        << ',' << r.n_eff_ratio << ',' << (r.resampled ? 1 : 0) << ',' << r.observations << ','
        << r.pairs.size() << ',' << r.landmark_count << ',' << r.candidate_count << ','
        << r.timing.predict_ms << ',' << r.timing.update_ms << ',' << r.timing.resample_ms << ','
        << r.timing.total_ms << ',' << r.log_evidence << ',' << r.best_island << '\n';
    if (icsv.is_open()) {
      icsv << r.frame << ',' << LogTime{r.time_s} << ',' << r.best_island;
      for (double e : r.island_log_evidence) icsv << ',' << e;
      icsv << '\n';
    }
  }
};

void writeMapFile(const std::filesystem::path& path, const std::string& what,
                  const std::vector<SlamLandmark>& map) {
  OutputFile m = openOutput(path);
  writeSlamMap(m, what, map);
  m.commit();
}

// The run's trajectories and maps (slam_io.h for the formats).
void writeRunFiles(const std::filesystem::path& out, const SlamRunner& runner,
                   const SlamRunSummary& sum, const OdometryCorrectionRun& odo) {
  writeTumTrajectory((out / "best.tum").string(), sum.best_path);
  writeTumTrajectory((out / "mean.tum").string(), sum.mean_track);
  if (!odo.t.empty()) writeOdometryCorrectionCsv((out / "odometry_correction.csv").string(), odo);
  writeMapFile(out / "map.txt", "best particle", sum.map);
  // With islands: each island's heaviest particle's path, to compare the islands' hypotheses
  // (after the last frame's update and any resampling: a resampled island's particles weigh
  // alike, and its first particle is then a draw from its weighted set).
  const std::vector<std::size_t> lead = slamIslandLeaders(runner.filter());
  const SlamState& st = runner.filter().state();
  for (std::size_t k = 0; lead.size() > 1 && k < lead.size(); ++k) {
    if (lead[k] == st.poses.size()) continue;
    const std::string stem = "island_" + std::to_string(k);
    writeTumTrajectory((out / (stem + ".tum")).string(), slamPathPoses(st.paths[lead[k]]));
    writeMapFile(out / (stem + "_map.txt"), "island " + std::to_string(k) + "'s heaviest particle",
                 runner.mapOf(lead[k]));
  }
  // Camera logs with slam_refine: the last frame's bundle adjustment of the run.
  if (sum.refined) {
    writeTumTrajectory((out / "refined.tum").string(), sum.refined->path);
    writeMapFile(out / "map_refined.txt", "bundle-adjusted", sum.refined->map);
  }
  if (sum.smoothed) {
    writeTumTrajectory((out / "smoothed.tum").string(), sum.smoothed->path);
    writeMapFile(out / "map_smoothed.txt", "the cloud's smoothed estimate", sum.smoothed->map);
  }
}

// Prints the evaluation (one line, after the run's own figures).
void printEvaluation(RunSummary& summary, const SlamRunEvaluation& ev, const SlamRunSummary& sum, double temper,
                     bool idsDropped) {
  const EvaluationResult& eb = ev.best;
  summary.printf("  ATE RMSE aligned: best %.4f m, mean %.4f m", eb.ate_aligned_m.rmse,
               ev.mean.ate_aligned_m.rmse);
  using Ref = SlamRunEvaluation::Reference;
  if (ev.reference == Ref::SceneCast || ev.reference == Ref::Triangulated) {
    const auto& e = ev.map_errors_m;
    const double len = eb.gt_length_m;
    summary.printf(
                 "  path %.2f m (ATE %.2f%% of it)  landmark error median %.4f m (%zu landmarks, "
                 "reference: %s)",
                 len, len > 0 ? 100.0 * eb.ate_aligned_m.rmse / len : 0.0, medianOf(e), e.size(),
                 ev.reference == Ref::SceneCast
                     ? "feature rays from the true poses cast into the simulated scene"
                     : "triangulated from the true poses");
    if (ev.refined) {
      const EvaluationResult& er = *ev.refined;
      const SlamRefineSummary& rf = *sum.refined;
      summary.printf(
                   "  refined (slam_refine): ATE %.4f m (%.2f%% of the path), map median %.4f m "
                   "(%zu pixel factors, %zu beyond the Huber threshold, cost %.1f -> %.1f in %d "
                   "iterations, %s)",
                   er.ate_aligned_m.rmse, len > 0 ? 100.0 * er.ate_aligned_m.rmse / len : 0.0,
                   medianOf(ev.refined_map_errors_m), rf.observations, rf.outliers,
                   rf.initial_cost, rf.final_cost, rf.iterations, rf.termination.c_str());
      if (rf.windows > 1)
        summary.printf("  refined in %zu overlapping windows, %zu corrections carried "
                       "onto the frames after their window",
                       rf.windows, rf.windows_carried);
      if (!rf.note.empty()) summary.printf("  refined: %s", rf.note.c_str());
    }
    if (ev.smoothed)
      summary.printf("  smoothed (temper %g): ATE %.4f m, map median %.4f m", temper,
                   ev.smoothed->ate_aligned_m.rmse, medianOf(ev.smoothed_map_errors_m));
  } else if (ev.reference == Ref::TrueMap) {
    const auto& e = ev.map_errors_m;
    summary.printf("  landmark error median %.4f m (%zu landmarks%s)", medianOf(e), e.size(),
                 idsDropped ? ", each to the nearest true one" : "");
    if (ev.smoothed)
      summary.printf("  smoothed (temper %g): ATE %.4f m, landmark error median %.4f m",
                   temper, ev.smoothed->ate_aligned_m.rmse, medianOf(ev.smoothed_map_errors_m));
  }
}

int runSlamCommand(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  if (a.has("dataset") == a.has("demo")) throw UsageError("give exactly one of --dataset, --demo");
  if (!a.has("out")) throw UsageError("--out DIR is required");
  const std::unique_ptr<Dataset> owned = openCommandLog(a, &p, true);
  const Dataset& d = *owned;
  SlamRunner runner(d, p);
  OutputDir out(a.value("out"), a.has("force"));
  installStopHandlers();
  const SlamOptions& slamOpts = runner.filter().options();
  SlamFrameFiles files;
  files.open(out, static_cast<std::size_t>(std::min(slamOpts.slam_islands, slamOpts.slam_particles)));
  const std::size_t n = d.size();
  std::size_t lastPct = 101;
  // The end-of-run bundle adjustment (camera logs, inside the last frame): its progress after
  // "slam: 100%"; a stop signal ends it after the current iteration (the refined files then
  // hold what was done).
  bool refining = false;
  runner.setRefineProgress([&](const SlamRefineIteration& it) {
    if (!refining)
      std::cerr << "\rslam: 100% (" << n << "/" << n << " frames), bundle adjustment of the run:\n";
    std::cerr << "\rslam: refining window " << it.window + 1 << "/" << it.windows << " (frames "
              << it.first_frame << "-" << it.end_frame - 1 << "), iteration " << it.iteration
              << ", cost " << std::fixed << std::setprecision(1) << it.cost << std::defaultfloat
              << "   " << std::flush;
    refining = true;
    return stopSignal() == 0;
  });
  OdometryCorrectionRun odo;
  SlamFeatureTracks tracks;  // camera logs: every association, for the reference landmarks
  // A stop signal ends the run at the frame boundary (runSlam keeps the last frame's path and
  // map); the outputs hold the frames done.
  double lastT = std::nan("");
  auto each = [&](const SlamFrameResult& r) {
    lastT = r.time_s;
    if (runner.cameraMode() && r.ground_truth) tracks.add(*r.ground_truth, r.pairs);
    if (r.odometry_correction.enabled) {
      odo.t.push_back(r.time_s);
      odo.results.push_back(r.odometry_correction);
    }
    files.add(r);
    if (refining) std::cerr << "\n";  // keep the refinement's last line
    refining = false;
    if (r.refined && !r.refined->note.empty())
      std::cerr << "slam: refine: " << r.refined->note << "\n";
    const std::size_t pct = (r.frame + 1) * 100 / n;
    if (pct != lastPct && pct % 5 == 0) {
      std::cerr << "\rslam: " << pct << "% (" << r.frame + 1 << "/" << n << " frames, "
                << r.landmark_count << " landmarks, " << r.candidate_count << " candidates)";
      lastPct = pct;
    }
    return stopSignal() ? RunControl::Stop : RunControl::Continue;
  };
  const SlamRunSummary sum = runSlam(runner, each);
  std::cerr << "\n";
  files.csv.commit();
  if (files.icsv.is_open()) files.icsv.commit();
  writeRunFiles(out.path(), runner, sum, odo);
  p.save((out / "params.json").string());
  RunSummary summary;
  summary.printf("frames %zu  landmarks %zu  log evidence %.3f", sum.frames, sum.map.size(),
                 runner.filter().state().log_evidence);
  if (slamOpts.slam_islands > 1) {
    const auto ev = runner.filter().islandLogEvidence();
    const auto best = static_cast<std::size_t>(std::max_element(ev.begin(), ev.end()) - ev.begin());
    summary.printf(" (island %zu of %zu: %.3f)", best, ev.size(), ev[best]);
  }
  if (!d.groundTruthTrack().empty()) {
    SlamEvaluationInputs in;
    in.camera = runner.cameraMode();
    in.tracks = &tracks;
    in.ids_dropped = p.choice("slam_association") == "hungarian";
    // A simulated log: each feature ray from the true pose cast into the known scene;
    // otherwise triangulated from the true poses (the log's own landmark map has other ids).
    std::optional<SimWorld> world;
    if (in.camera && a.has("dataset")) {
      if (const auto so = readSimulatorOptions(a.value("dataset"))) world = makeWorld(*so);
    }
    if (world)
      in.cast = [&world](const Eigen::Vector3d& o, const Eigen::Vector3d& dir, Eigen::Vector3d* hit) {
        return castRayToScene(*world, o, dir, hit);
      };
    const SlamRunEvaluation ev = evaluateSlamRun(d, sum, in, EvaluationOptions::fromParams(p));
    printEvaluation(summary, ev, sum, slamOpts.slam_smooth_temper, in.ids_dropped);
    if (ev.reference == SlamRunEvaluation::Reference::SceneCast ||
        ev.reference == SlamRunEvaluation::Reference::Triangulated) {
      OutputFile le = openOutput(out / "landmark_errors.csv");
      writeSlamLandmarkErrorsCsv(le, sum.map, ev.reference_map, ev.map_errors_m,
                                 ev.refined ? &ev.refined_map_errors_m : nullptr);
      le.commit();
    }
  }
  summary.printf("\n");
  if (d.info().odometry_synthetic)  // say it wherever the figures go (params.json has the flag)
    summary.printf("odometry: %s\n", d.info().odometry_source.c_str());
  return finishRun(out, summary, sum.frames, n, lastT);
}

Command makeCommand() {
  Command c;
  c.name = "slam";
  c.summary = "FastSLAM of a bearing-only or camera log (no map given)";
  c.usage =
      "monoscope-cli slam --dataset PATH|--demo [--robot N] [--params FILE] "
      "[--set name=value ...] --out DIR [--force]";
  c.details =
      "Runs FastSLAM (1.0, or 2.0 with slam_proposal=fastslam2) with Davison's depth-histogram\n"
      "landmark initialization (parameters slam_*, the motion alphas and seed; see\n"
      "'monoscope-cli params'; candidates shared or per particle, slam_candidates) over every\n"
      "frame of the log, from the first ground-truth pose, without the log's landmark map.\n"
      "Writes into DIR:\n"
      "  best.tum     the final best particle's path (TUM, yaw = beta + pi/2)\n"
      "  mean.tum     the weighted-mean pose per frame (TUM)\n"
      "  map.txt      the best particle's landmarks with covariances\n"
      "  frames.csv   N_eff, landmark and candidate counts, timing, log evidence per frame\n"
      "  islands.csv  with slam_islands > 1: the best particle's island and each island's log\n"
      "               evidence (nats) per frame\n"
      "  island_K.tum, island_K_map.txt  with slam_islands > 1: the path and map of island K's\n"
      "               heaviest particle at the end\n"
      "  smoothed.tum, map_smoothed.txt  the cloud's smoothed estimate at the end: every\n"
      "               particle's path and map averaged (islands weighed by slam_smooth_temper)\n"
      "  odometry_correction.csv  with --set odometry_correction=on: the turn scale, drift and\n"
      "               objective per frame (docs/odometry.md)\n"
      "  params.json  the parameters used\n"
      "  summary.txt  'complete: N frames' or 'partial: stopped by SIGINT after frame K of N\n"
      "               (t = T s)', then the summary printed on stdout\n"
      "  landmark_errors.csv  camera logs with ground truth: each landmark, its reference\n"
      "               point and error\n"
      "and prints the aligned ATE and the median landmark error when the log has ground truth.\n"
      "Camera logs (no bearings; images and a camera): U-SURF per frame, association with the\n"
      "match_* cost and the Hungarian method, pixel updates (slam_pixel_sigma); the reference of\n"
      "a landmark is its features' rays from the true poses cast into the simulated scene\n"
      "(simulator logs) or triangulated from the true poses. Simulator loop:\n"
      "--params eval/slam_camera.json.\n"
      "MRCLAM: --dataset .../MRCLAM_Dataset6 --robot N --params eval/slam_mrclam.json\n"
      "(docs/slam.md).\n"
      "DIR must be new or empty, or hold an earlier run, which --force replaces. SIGINT or\n"
      "SIGTERM stops the run after the current frame: every file is written for the frames done\n"
      "(no end-of-run refinement or smoothing) and the exit status is 130 (SIGINT) or 143\n"
      "(SIGTERM); during the end-of-run refinement it stops that after the current iteration\n"
      "(refined.tum and map_refined.txt hold what was done, docs/refine.md). A second signal\n"
      "stops at once.";
  c.options = {{"dataset", 1, false, "PATH", "log to read (native, MRCLAM, ...)"},
               {"demo", 0, false, "", "use the built-in synthetic bearing-only log"},
               {"robot", 1, false, "N", "MRCLAM robot 1..5 (sets data_robot)"},
               {"out", 1, false, "DIR", "output folder (created)"},
               forceOption()};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runSlamCommand;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
