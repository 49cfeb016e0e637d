// Turns core's per-frame results (and the dataset they came from) into the views' models.
// The only place that knows both core's result structs and the widgets' model structs.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "monoscope/dataset.h"
#include "monoscope/localization.h"
#include "monoscope/session.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"

namespace monoscope::gui {

// The frame's image as a QImage (grey or BGR -> RGB); a null image when there is none.
QImage frameImage(const Dataset& d, std::size_t k);

// The frame's image with its overlays. For a camera log stepped by MCL (the result carries the
// keypoints and the matcher's result) the overlays are the matcher's: see addMatchOverlay.
// Otherwise the predictions are the landmarks' projections from the estimate.
// The matcher the image view's comparison overlay shows: "nn" (nearest neighbour) or "ratio"
// (nearest neighbour kept when nearer than `ratio` times the second nearest: match_ratio).
struct Comparison {
  std::string matcher = "nn";
  double ratio = 0.8;
};
widgets::ImageViewModel imageModel(const Dataset& d, const FrameResult& r, const Comparison& cmp = {});

// The matcher's view of a frame, into `m`: features = r.keypoints (scale circle, orientation,
// Laplacian sign from class_id), predictions = the cost matrix's rows (predicted_px with the
// ellipse of innovation_cov_px2, landmark id from match_landmark_ids; grey when unmatched), the
// cost matrix (+inf where match.gate forbids) for the per-feature explanation, and per feature
// (column j) its outcome:
//   Matched       feature_to_landmark[j] >= 0: a line to that landmark's prediction;
//   GatedOut      unmatched and every landmark forbidden for it (gate or sign): a dashed line
//                 to the forbidden landmark nearest in Mahalanobis distance;
//   NewCandidate  unmatched although some landmark was allowed: leaving it unmatched was
//                 cheaper (the matcher's "new landmark candidate");
//   Unmatched     no landmark was predicted in view at all (nothing to match against).
// The comparison overlay (cmp: "nn" or "ratio") is computed on the descriptor distances
// (match.desc_dist) among the features whose Laplacian sign allows the pair.
// Returns false (m unchanged) when r has no camera data.
bool addMatchOverlay(const MclFrameResult& r, widgets::ImageViewModel* m, const Comparison& cmp = {});

// A camera-log frame's matcher data, from MCL or from SLAM (whose rows are the landmarks in view
// and then the candidates in view; row_ids holds either id).
// The result's association facet (session.h).
using CameraMatch = AssociationFacet;
// The result's camera data; nullopt for results without (bearing logs, other estimators).
std::optional<CameraMatch> cameraMatchOf(const FrameResult& r);
bool addMatchOverlay(const CameraMatch& c, widgets::ImageViewModel* m, const Comparison& cmp = {});

// The assignment view's model: match.cost with +inf where match.gate forbids a pair, the chosen
// column per row, the rows' landmark ids. Empty for results without a matcher result.
widgets::AssignmentViewModel assignmentModel(const FrameResult& r);

// The odometry-correction series over time (turn scale, drift, objective) from the session's
// per-frame metrics "odo_turn_scale", "odo_drift_rad_per_m", "odo_objective"; no series when
// the run has no odometry correction. `current`: the frame of the cursor (-1: none).
widgets::SeriesModel correctionModel(const std::vector<FrameSummary>& track, long current);
// The islands of a SLAM run (slam_islands > 1) over time, from the frames' typed series
// (SlamFrameResult::island_log_evidence documents them): panel 0, each island's log evidence
// minus the leader's (series "island_bf", index k, nats, drawn no lower than
// kIslandFloorNats); panel 1,
// the best particle's island ("best_island", drawn as steps: a change at frame k adds the point
// (t_k, previous island) before (t_k, new island)); panel 2, the leader's margin over the
// runner-up ("island_margin", nats). The title names the current frame's best island, the
// leading island and its margin ("islands: best particle in 1, leader 2 by 1.8 nats"). No
// series (and a title that says why) for runs without islands.
inline constexpr double kIslandFloorNats = -30.0;
widgets::SeriesModel islandModel(const std::vector<FrameSummary>& track, long current);
// The time-series dock: every per-frame quantity of the frames computed so far, by label:
// "position error [m]" and "heading error [deg]" (against the log's ground truth, when it has
// one), each metric (its name), each typed series ("island_bf[2]"), each stage's timing
// ("time: predict [ms]"); in first-seen order.
std::vector<std::string> seriesChoices(const Dataset& d, const std::vector<FrameSummary>& track);
// One of them over time (s from the first frame), with the cursor at frame `current`; a title
// that says what is missing when nothing is there.
widgets::SeriesModel metricSeriesModel(const Dataset& d, const std::vector<FrameSummary>& track,
                                       const std::string& choice, long current);
widgets::BearingStripModel bearingModel(const Dataset& d, const FrameResult& r);
// `track`: the session's summaries of the frames computed so far, in frame order.
widgets::MapModel mapModel(const Dataset& d, const FrameResult& r,
                           const std::vector<FrameSummary>& track);
// The depth histogram of a SLAM candidate: `candidate` = its id, or -1 for the live candidate
// observed most often (ties: the newest).
// A `candidate` that is no longer one (converted into a landmark, or dropped) gives an empty
// histogram whose title says which.
widgets::DepthHistogramModel depthModel(const FrameResult& r, int candidate = -1);
// The choices of the landmark-histogram view's candidate box for a SLAM result: (-1,
// "automatic: ..."), then every live candidate (id, "id: observations, hypotheses alive"), then
// `selected` when it is no longer a candidate. Empty for other results.
std::vector<std::pair<int, std::string>> candidateChoices(const FrameResult& r, int selected);
widgets::ParticleHistogramModel particleModel(const Dataset& d, const FrameResult& r,
                                              const std::vector<FrameSummary>& track);
// Fixed map bounds for a dataset (odometry, ground truth, landmarks), so the view holds still.
std::vector<double> datasetBounds(const Dataset& d);

}  // namespace monoscope::gui
