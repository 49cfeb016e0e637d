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
// `track`: the estimator's poses of the frames computed so far, (frame, pose) in frame order.
widgets::MapModel mapModel(const Dataset& d, const FrameResult& r,
                           const std::vector<std::pair<std::size_t, Pose2>>& track);
// Fixed map bounds for a dataset (odometry, ground truth, landmarks), so the view holds still.
std::vector<double> datasetBounds(const Dataset& d);

}  // namespace monoscope::gui
