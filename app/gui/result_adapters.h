// Turns core's per-frame results (and the dataset they came from) into the views' models.
// The only place that knows both core's result structs and the widgets' model structs.
#pragma once

#include <utility>
#include <vector>

#include "monoscope/dataset.h"
#include "monoscope/session.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"

namespace monoscope::gui {

// The frame's image as a QImage (grey or BGR -> RGB); a null image when there is none.
QImage frameImage(const Dataset& d, std::size_t k);

widgets::ImageViewModel imageModel(const Dataset& d, const FrameResult& r);
widgets::BearingStripModel bearingModel(const Dataset& d, const FrameResult& r);
// `track`: the session's summaries of the frames computed so far, in frame order.
widgets::MapModel mapModel(const Dataset& d, const FrameResult& r,
                           const std::vector<FrameSummary>& track);
// The depth histogram of a SLAM candidate: `candidate` = its id, or -1 for the newest alive one.
widgets::DepthHistogramModel depthModel(const FrameResult& r, int candidate = -1);
widgets::ParticleHistogramModel particleModel(const Dataset& d, const FrameResult& r,
                                              const std::vector<FrameSummary>& track);
// Fixed map bounds for a dataset (odometry, ground truth, landmarks), so the view holds still.
std::vector<double> datasetBounds(const Dataset& d);

}  // namespace monoscope::gui
