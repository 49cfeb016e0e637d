// The main window's table of views (one row per view: its name, title, place, how it is
// made, its adapter) and what drives it: which views are shown, adapting them, grabbing them.
#include "main_window.h"

#include <QApplication>
#include <QColor>
#include <QComboBox>
#include <QDockWidget>
#include <QHBoxLayout>
#include <QIcon>
#include <QLabel>
#include <QPixmap>
#include <QSignalBlocker>
#include <QTabWidget>
#include <QToolButton>
#include <QVBoxLayout>

#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/motion_preview_view.h"
#include "monoscope_widgets/timeline.h"
#include "result_adapters.h"

namespace monoscope::gui {

const std::vector<MainWindow::ViewSpec>& MainWindow::viewSpecs() {
  // One row per view, in tab order (the image pane first). `make` creates the view under the
  // parent and returns its row: the page, the widget grabbed and the adapter.
  static const std::vector<ViewSpec> specs = {
      {"image", "", Place::Pane, [](MainWindow& w, QWidget* parent) {
         // The image with its overlays, and the bearing strip for bearing-only logs.
         auto* left = new QWidget(parent);
         auto* lcol = new QVBoxLayout(left);
         lcol->setContentsMargins(0, 0, 0, 0);
         w.imageView_ = new widgets::ImageView(left);
         w.imageView_->setObjectName("imageView");
         w.bearingStrip_ = new widgets::BearingStrip(left);
         w.bearingStrip_->setObjectName("bearingStrip");
         lcol->addWidget(w.imageView_, 1);
         // One toggle per matching outcome, with its count at this frame.
         auto* outcomeBox = new QWidget(left);
         outcomeBox->setMinimumWidth(100);  // never widens the window
         auto* outcomes = new QHBoxLayout(outcomeBox);
         outcomes->setContentsMargins(2, 0, 2, 0);
         struct Outcome {
           widgets::FeatureOutcome o;
           const char* name;
           QColor colour;
         };
         const Outcome kinds[] = {{widgets::FeatureOutcome::Matched, "matched", QColor(40, 200, 70)},
                                  {widgets::FeatureOutcome::NewCandidate, "new candidate", QColor(250, 150, 20)},
                                  {widgets::FeatureOutcome::Unmatched, "unmatched", QColor(170, 170, 170)},
                                  {widgets::FeatureOutcome::GatedOut, "gated out", QColor(230, 40, 40)}};
         std::vector<std::pair<QToolButton*, Outcome>> buttons;
         for (const auto& k : kinds) {
           auto* b = new QToolButton(outcomeBox);
           b->setObjectName(QString("outcome ") + k.name);
           b->setText(k.name);
           b->setCheckable(true);
           b->setChecked(true);
           b->setAutoRaise(true);
           QPixmap swatch(10, 10);
           swatch.fill(k.colour);
           b->setIcon(QIcon(swatch));
           b->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
           b->setToolTip(QString("Show or hide the features whose outcome is: ") + k.name);
           const widgets::FeatureOutcome o = k.o;
           connect(b, &QToolButton::toggled, w.imageView_, [&w, o](bool on) { w.imageView_->setOutcomeVisible(o, on); });
           outcomes->addWidget(b);
           buttons.emplace_back(b, k);
         }
         outcomes->addStretch(1);
         lcol->addWidget(outcomeBox);
         lcol->addWidget(w.bearingStrip_);
         return ViewRow{{}, {}, Place::Tab, left, w.imageView_, [&w, buttons] {
                          w.imageView_->setModel(imageModel(*w.dataset_, *w.result_, w.comparison()));
                          w.bearingStrip_->setModel(bearingModel(*w.dataset_, *w.result_));
                          for (const auto& [b, k] : buttons)
                            b->setText(QString("%1 %2").arg(k.name).arg(w.imageView_->outcomeCount(k.o)));
                        }};
       }},
      {"preview", "Motion preview", Place::Tab, [](MainWindow& w, QWidget* parent) {
         w.preview_ = new widgets::MotionPreviewView(parent);
         w.preview_->setObjectName("motionPreview");
         return ViewRow{{}, {}, Place::Tab, w.preview_, w.preview_, {}};  // follows the parameters only
       }},
      {"map", "Map", Place::Tab, [](MainWindow& w, QWidget* parent) {
         // The legend above the map: one toggle per layer, with Fit and Follow robot.
         auto* page = new QWidget(parent);
         auto* col = new QVBoxLayout(page);
         col->setContentsMargins(0, 0, 0, 0);
         col->setSpacing(0);
         // Its own minimum width stays small: the legend never widens the window.
         auto* legendBox = new QWidget(page);
         legendBox->setMinimumWidth(100);
         auto* legend = new QGridLayout(legendBox);
         legend->setContentsMargins(2, 2, 2, 2);
         legend->setSpacing(0);
         auto* v = new widgets::MapView(page);
         int i = 0;
         auto place = [&](QToolButton* b) {
           b->setAutoRaise(true);
           legend->addWidget(b, i / 7, i % 7);
           ++i;
         };
         for (const auto& layer : widgets::MapView::layerNames()) {
           auto* b = new QToolButton(legendBox);
           b->setObjectName(QString::fromStdString("layer " + layer));
           b->setText(QString::fromStdString(layer == "ground truth" ? "truth" : layer));
           b->setToolTip(QString::fromStdString("Show or hide the " + layer));
           b->setCheckable(true);
           b->setChecked(true);
           unsigned char c[3];
           widgets::MapView::layerColour(layer, c);
           QPixmap swatch(10, 10);
           swatch.fill(QColor(c[0], c[1], c[2]));
           b->setIcon(QIcon(swatch));
           b->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
           connect(b, &QToolButton::toggled, v, [v, layer](bool on) { v->setLayerVisible(layer, on); });
           place(b);
         }
         auto* fit = new QToolButton(legendBox);
         fit->setObjectName("mapFit");
         fit->setText("Fit");
         fit->setToolTip("Frame the whole log (the view keeps your zoom and pan otherwise)");
         connect(fit, &QToolButton::clicked, v, &widgets::MapView::fit);
         place(fit);
         auto* follow = new QToolButton(legendBox);
         follow->setObjectName("mapFollow");
         follow->setText("Follow robot");
         follow->setToolTip("Keep the estimate at the centre");
         follow->setCheckable(true);
         connect(follow, &QToolButton::toggled, v, &widgets::MapView::setFollow);
         place(follow);
         col->addWidget(legendBox);
         col->addWidget(v, 1);
         return ViewRow{{}, {}, Place::Tab, page, v, [&w, v] { v->setModel(mapModel(*w.dataset_, *w.result_, *w.track_)); }};
       }},
      {"particles", "Particles", Place::Tab, [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::ParticleHistogramView(parent);
         return ViewRow{{}, {}, Place::Tab, v, v,
                        [&w, v] { v->setModel(particleModel(*w.dataset_, *w.result_, *w.track_)); }};
       }},
      {"landmark-histogram", "Landmark histogram", Place::Tab, [](MainWindow& w, QWidget* parent) {
         // The candidate box above the histogram.
         auto* page = new QWidget(parent);
         auto* col = new QVBoxLayout(page);
         col->setContentsMargins(0, 0, 0, 0);
         auto* line = new QHBoxLayout;
         line->addWidget(new QLabel("Candidate:", page));
         w.candidateBox_ = new QComboBox(page);
         w.candidateBox_->setObjectName("candidateBox");
         line->addWidget(w.candidateBox_, 1);
         col->addLayout(line);
         w.depthView_ = new widgets::DepthHistogramView(page);
         col->addWidget(w.depthView_, 1);
         connect(w.candidateBox_, QOverload<int>::of(&QComboBox::activated), &w,
                 [&w](int i) { w.selectCandidate(w.candidateBox_->itemData(i).toInt()); });
         return ViewRow{{}, {}, Place::Tab, page, w.depthView_, [&w] {
                          w.depthView_->setModel(depthModel(*w.result_, w.selectedCandidate_));
                          w.fillCandidateBox();
                        }};
       }},
      {"assignment", "Assignment", Place::Tab, [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::AssignmentView(parent);
         return ViewRow{{}, {}, Place::Tab, v, v, [&w, v] { v->setModel(assignmentModel(*w.result_)); }};
       }},
      {"correction", "Odometry correction", Place::Tab, [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::SeriesView(parent);
         v->setObjectName("correctionView");
         v->setModel(correctionModel({}, -1));
         return ViewRow{{}, {}, Place::Tab, v, v, [&w, v] {
                          v->setModel(correctionModel(*w.track_, static_cast<long>(w.result_->frame)));
                        }};
       }},
      {"islands", "Islands", Place::Tab, [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::SeriesView(parent);
         v->setObjectName("islandView");
         v->setModel(islandModel({}, -1));
         return ViewRow{{}, {}, Place::Tab, v, v, [&w, v] {
                          v->setModel(islandModel(*w.track_, static_cast<long>(w.result_->frame)));
                        }};
       }},
      {"series", "Plots", Place::Dock, [](MainWindow& w, QWidget* parent) {
         // Any per-frame quantity over time, the cursor at the current frame; click to seek.
         auto* box = new QWidget(parent);
         auto* col = new QVBoxLayout(box);
         col->setContentsMargins(0, 0, 0, 0);
         w.seriesChoice_ = new QComboBox(box);
         w.seriesChoice_->setObjectName("seriesChoice");
         w.seriesChoice_->setFocusPolicy(Qt::StrongFocus);
         col->addWidget(w.seriesChoice_);
         auto* v = new widgets::SeriesView(box);
         v->setObjectName("seriesView");
         v->setMinimumHeight(160);
         widgets::SeriesModel none;
         none.title = "no frames computed yet: open a log";
         v->setModel(none);
         col->addWidget(v, 1);
         connect(w.seriesChoice_, QOverload<int>::of(&QComboBox::activated), &w, [&w] {
           if (ViewRow* r = w.row("series")) {
             r->stale = true;
             w.adapt(*r);
           }
         });
         connect(v, &widgets::SeriesView::timeClicked, &w, [&w](double t) { w.seekTime(t); });
         return ViewRow{{}, {}, Place::Dock, box, v, [&w, v] {
                          const QString keep = w.seriesChoice_->currentText();
                          {
                            const QSignalBlocker block(w.seriesChoice_);
                            w.seriesChoice_->clear();
                            for (const auto& c : seriesChoices(*w.dataset_, *w.track_))
                              w.seriesChoice_->addItem(QString::fromStdString(c));
                            const int i = w.seriesChoice_->findText(keep);
                            if (i >= 0) w.seriesChoice_->setCurrentIndex(i);
                          }
                          v->setModel(metricSeriesModel(*w.dataset_, *w.track_,
                                                        w.seriesChoice_->currentText().toStdString(),
                                                        static_cast<long>(w.result_->frame)));
                        }};
       }},
  };
  return specs;
}

QStringList MainWindow::viewNames() {
  QStringList names{"window"};
  for (const auto& s : viewSpecs()) names << s.name;
  return names;
}

MainWindow::ViewRow* MainWindow::row(const QString& name) {
  for (auto& r : rows_)
    if (r.name == name) return &r;
  return nullptr;
}

const MainWindow::ViewRow* MainWindow::row(const QString& name) const {
  return const_cast<MainWindow*>(this)->row(name);
}

bool MainWindow::shown(const ViewRow& r) const {
  switch (r.place) {
    case Place::Pane: return true;
    case Place::Tab: return views_->currentWidget() == r.page;
    case Place::Dock: return r.page->isVisible();
  }
  return false;
}

void MainWindow::seekTime(double sinceStart) {
  if (!dataset_ || dataset_->empty()) return;
  const double t = dataset_->frame(0).t + sinceStart;
  long k = 0;
  for (std::size_t i = 0; i < dataset_->size() && dataset_->frame(i).t <= t; ++i) k = static_cast<long>(i);
  seek(k);
}

void MainWindow::adapt(ViewRow& r) {
  if (!r.stale) return;
  r.stale = false;
  if (!r.adapt || !dataset_ || !result_ || !track_) return;
  r.adapt();
  ++r.updates;
}

void MainWindow::refreshShownViews() {
  for (auto& r : rows_)
    if (shown(r)) adapt(r);
}

QWidget* MainWindow::view(const QString& name) {
  ViewRow* r = row(name);
  if (!r) return nullptr;
  adapt(*r);
  return r->widget;
}

int MainWindow::viewUpdates(const QString& name) const {
  const ViewRow* r = row(name);
  return r ? r->updates : 0;
}

widgets::ImageView* MainWindow::imageView() { return static_cast<widgets::ImageView*>(view("image")); }
widgets::MapView* MainWindow::mapView() { return static_cast<widgets::MapView*>(view("map")); }
widgets::ParticleHistogramView* MainWindow::particleView() {
  return static_cast<widgets::ParticleHistogramView*>(view("particles"));
}
widgets::AssignmentView* MainWindow::assignmentView() {
  return static_cast<widgets::AssignmentView*>(view("assignment"));
}
widgets::DepthHistogramView* MainWindow::depthView() {
  return static_cast<widgets::DepthHistogramView*>(view("landmark-histogram"));
}
QComboBox* MainWindow::candidateBox() {
  view("landmark-histogram");
  return candidateBox_;
}
widgets::SeriesView* MainWindow::correctionView() {
  return static_cast<widgets::SeriesView*>(view("correction"));
}
widgets::SeriesView* MainWindow::seriesView() { return static_cast<widgets::SeriesView*>(view("series")); }
QComboBox* MainWindow::seriesChoice() {
  view("series");
  return seriesChoice_;
}
widgets::SeriesView* MainWindow::islandView() { return static_cast<widgets::SeriesView*>(view("islands")); }

void MainWindow::selectCandidate(int id) {
  selectedCandidate_ = id;
  if (ViewRow* r = row("landmark-histogram")) {
    r->stale = true;
    adapt(*r);
  }
  if (!result_) fillCandidateBox();
}

void MainWindow::fillCandidateBox() {
  const QSignalBlocker block(candidateBox_);
  candidateBox_->clear();
  if (!result_) return;
  for (const auto& [id, text] : candidateChoices(*result_, selectedCandidate_)) {
    candidateBox_->addItem(QString::fromStdString(text), id);
    if (id == selectedCandidate_) candidateBox_->setCurrentIndex(candidateBox_->count() - 1);
  }
}

QImage MainWindow::grabView(const QString& view, QSize size) {
  waitIdle();
  previewUpdate_.flush();
  for (auto* v : findChildren<widgets::VtkView*>()) v->flushRender();
  QApplication::processEvents();
  ViewRow* r = row(view);
  if (!r) return grab().toImage();
  if (r->place != Place::Pane) {
    if (r->place == Place::Tab) views_->setCurrentWidget(r->page);
    else r->page->show();
    QApplication::processEvents();
  }
  if (size.isValid()) {
    // Exactly this size: the view fixed, the window (or a dock, floated) grown around it.
    if (r->place == Place::Dock) static_cast<QDockWidget*>(r->page)->setFloating(true);
    r->widget->setFixedSize(size);
    if (r->place == Place::Dock) r->page->adjustSize();
    else resize(this->size().expandedTo(minimumSizeHint()));
    for (int i = 0; i < 3; ++i) QApplication::processEvents();
  }
  adapt(*r);
  QImage img;
  if (auto* v = qobject_cast<widgets::VtkView*>(r->widget)) img = v->grabView();
  else img = r->widget->grab().toImage();
  if (size.isValid()) {
    r->widget->setMinimumSize(0, 0);
    r->widget->setMaximumSize(QWIDGETSIZE_MAX, QWIDGETSIZE_MAX);
  }
  return img;
}

}  // namespace monoscope::gui
