#include "main_window.h"

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QIcon>
#include <QPixmap>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QProgressBar>
#include <QCloseEvent>
#include <QSaveFile>
#include <QSettings>
#include <QShortcut>
#include <QSignalBlocker>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/preview.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/motion_preview_view.h"
#include "monoscope_widgets/param_panel.h"
#include "monoscope_widgets/sweep_view.h"
#include "monoscope_widgets/timeline.h"
#include "result_adapters.h"
#include "session_controller.h"

namespace monoscope::gui {

MainWindow::MainWindow(const ParamSet& initial, QString autosavePath, bool keepRecent,
                       QWidget* parent)
    : QMainWindow(parent),
      previewUpdate_([this] { updatePreview(); }, 30, this),
      sessionUpdate_([this] {
        if (dataset_) controller_->setParams(params(), rerunMode_->currentIndex() == 1);
      }, 150, this),
      viewUpdate_([this] { refreshShownViews(); }, 0, this),
      autosavePath_(std::move(autosavePath)),
      keepRecent_(keepRecent) {
  controller_ = new SessionController(this);
  buildUi();
  buildMenus();
  panel_->setParams(initial);
  savedParams_ = initial;
  updatePreview();
  updateTitle();
  setAcceptDrops(true);
  connect(controller_, &SessionController::opened, this, &MainWindow::onOpened);
  connect(controller_, &SessionController::resultReady, this, &MainWindow::onResult);
  connect(controller_, &SessionController::failed, this, &MainWindow::onFailed);
  connect(controller_, &SessionController::progress, this, [this](int d, int t, const QString& what) {
    progress_->setVisible(d < t);
    progress_->setRange(0, t);
    progress_->setValue(d);
    progress_->setFormat(what + " %p%");
  });
  connect(controller_, &SessionController::busyChanged, this, [this](bool busy) {
    cancel_->setEnabled(busy);
    if (!busy) progress_->setVisible(false);
  });
  buildShortcuts();
  syncEstimatorBox();
  if (keepRecent_) restoreLayout();
}

// Timeline keys work wherever the focus is (text editors keep their own arrows and space).
void MainWindow::buildShortcuts() {
  const std::pair<int, std::function<void()>> keys[] = {
      {Qt::Key_Left, [this] { timeline_->step(-1); }},
      {Qt::Key_Right, [this] { timeline_->step(1); }},
      {Qt::Key_PageUp, [this] { timeline_->step(-10); }},
      {Qt::Key_PageDown, [this] { timeline_->step(10); }},
      {Qt::Key_Home, [this] { timeline_->goTo(0); }},
      {Qt::Key_End, [this] { timeline_->goTo(static_cast<long>(timeline_->frameCount()) - 1); }},
      {Qt::Key_Space, [this] { timeline_->setPlaying(!timeline_->playing()); }}};
  for (const auto& [key, fn] : keys) {
    auto* sc = new QShortcut(QKeySequence(key), this);
    sc->setContext(Qt::ApplicationShortcut);
    connect(sc, &QShortcut::activated, this, fn);
  }
}

void MainWindow::syncEstimatorBox() {
  const QSignalBlocker block(estimatorBox_);
  estimatorBox_->setCurrentText(QString::fromStdString(params().choice("session_estimator")));
}

void MainWindow::restoreLayout() {
  QSettings s;
  restoreGeometry(s.value("window/geometry").toByteArray());
  restoreState(s.value("window/state").toByteArray());
  const int tab = s.value("window/view", -1).toInt();
  if (tab >= 0 && tab < views_->count()) views_->setCurrentIndex(tab);
}

void MainWindow::closeEvent(QCloseEvent* e) {
  if (keepRecent_) {
    QSettings s;
    s.setValue("window/geometry", saveGeometry());
    s.setValue("window/state", saveState());
    s.setValue("window/view", views_->currentIndex());
  }
  QMainWindow::closeEvent(e);
}

MainWindow::~MainWindow() = default;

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

const ParamSet& MainWindow::params() const { return panel_->params(); }

void MainWindow::buildUi() {
  setWindowTitle("Monoscope");
  setObjectName("MainWindow");

  auto* split = new QSplitter(Qt::Horizontal, this);
  // Left: the image pane; right: the view tabs.
  views_ = new QTabWidget(split);
  views_->setObjectName("views");
  for (const auto& spec : viewSpecs()) {
    QDockWidget* dock = nullptr;
    QWidget* parent = views_;
    if (spec.place == Place::Pane) parent = split;
    if (spec.place == Place::Dock) {
      dock = new QDockWidget(spec.title, this);
      dock->setObjectName(QString(spec.name) + "Dock");
      parent = dock;
    }
    ViewRow r = spec.make(*this, parent);
    r.name = spec.name;
    r.title = spec.title;
    r.place = spec.place;
    if (spec.place == Place::Tab) views_->addTab(r.page, r.title);
    if (dock) {
      dock->setWidget(r.page);
      addDockWidget(Qt::BottomDockWidgetArea, dock);
      dock->hide();  // View > Plots
      connect(dock, &QDockWidget::visibilityChanged, this, [this] { viewUpdate_.request(); });
      r.page = dock;
    }
    rows_.push_back(std::move(r));
  }
  split->addWidget(row("image")->page);
  split->addWidget(views_);
  split->setStretchFactor(0, 1);
  split->setStretchFactor(1, 1);
  setCentralWidget(split);
  connect(views_, &QTabWidget::currentChanged, this, [this] { viewUpdate_.request(); });
  // The assignment's rows are the image view's predictions, its columns the features.
  auto* assignment = static_cast<widgets::AssignmentView*>(row("assignment")->widget);
  connect(assignment, &widgets::AssignmentView::cellClicked, this,
          [this](int r, int col) { imageView_->selectPair(r, col); });
  connect(imageView_, &widgets::ImageView::featureSelected, this, [this, assignment](int f) {
    const auto& mp = imageView_->model().matched_prediction;
    const int r = f >= 0 && static_cast<std::size_t>(f) < mp.size() ? mp[static_cast<std::size_t>(f)] : -1;
    assignment->selectCell(r, f);
  });

  auto* pdock = new QDockWidget("Parameters", this);
  pdock->setObjectName("parametersDock");
  pdock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  auto* pbox = new QWidget(pdock);
  auto* pcol = new QVBoxLayout(pbox);
  pcol->setContentsMargins(0, 0, 0, 0);
  rerunMode_ = new QComboBox(pbox);
  rerunMode_->setObjectName("rerunMode");
  rerunMode_->addItems({"On change: re-run from the current frame", "On change: re-run from the start"});
  rerunMode_->setToolTip("From the current frame: results so far are kept and the new values apply "
                         "from the next frame. From the start: everything is recomputed.");
  pcol->addWidget(rerunMode_);
  panel_ = new widgets::ParamPanel(pbox);
  panel_->setMinimumWidth(280);
  pcol->addWidget(panel_, 1);
  pdock->setWidget(pbox);
  addDockWidget(Qt::RightDockWidgetArea, pdock);
  connect(panel_, &widgets::ParamPanel::paramsChanged, this,
          [this](const ParamSet&, const QString& name) { onParamsChanged(name); });

  // The toolbar: the estimator, without hunting for it among the parameters.
  auto* bar = addToolBar("Session");
  bar->setObjectName("sessionToolbar");
  bar->addWidget(new QLabel(" Estimator: ", bar));
  estimatorBox_ = new QComboBox(bar);
  estimatorBox_->setObjectName("estimatorBox");
  estimatorBox_->setFocusPolicy(Qt::StrongFocus);
  const auto* est = params().table().find("session_estimator");
  for (const auto& c : est->choices) estimatorBox_->addItem(QString::fromStdString(c));
  estimatorBox_->setToolTip(QString::fromStdString(est->help));
  bar->addWidget(estimatorBox_);
  connect(estimatorBox_, QOverload<int>::of(&QComboBox::activated), this, [this](int) {
    std::string why;
    if (!panel_->setValue("session_estimator", estimatorBox_->currentText().toStdString(), &why))
      status_->setText(QString::fromStdString(why));
  });

  auto* tdock = new QDockWidget("Timeline", this);
  tdock->setObjectName("timelineDock");
  tdock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  timeline_ = new widgets::Timeline(tdock);
  timeline_->setObjectName("timeline");
  tdock->setWidget(timeline_);
  addDockWidget(Qt::BottomDockWidgetArea, tdock);
  connect(timeline_, &widgets::Timeline::seekRequested, this, [this](long k) { seek(k); });

  status_ = new QLabel("No log is open: File > Open, drop a folder here, or start with --demo.", this);
  statusBar()->addWidget(status_, 1);
  progress_ = new QProgressBar(this);
  progress_->setMaximumWidth(240);
  progress_->setVisible(false);
  statusBar()->addPermanentWidget(progress_);
  cancel_ = new QToolButton(this);
  cancel_->setText("Cancel");
  cancel_->setEnabled(false);
  statusBar()->addPermanentWidget(cancel_);
  connect(cancel_, &QToolButton::clicked, this, [this] {
    cancelled_ = true;
    controller_->cancel();
  });
}

void MainWindow::buildMenus() {
  auto* file = menuBar()->addMenu("&File");
  auto* open = file->addAction("&Open log folder...");
  open->setShortcut(QKeySequence::Open);
  connect(open, &QAction::triggered, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Open a log folder (native, MRCLAM, TUM)");
    if (!dir.isEmpty()) openPath(dir);
  });
  auto* openFile = file->addAction("Open &CARMEN log file...");
  connect(openFile, &QAction::triggered, this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Open a CARMEN log", {}, "CARMEN logs (*.log *.clf *.txt);;All files (*)");
    if (!f.isEmpty()) openPath(f);
  });
  auto* demo = file->addAction("Open the &demo log");
  connect(demo, &QAction::triggered, this, &MainWindow::openDemo);
  // Sweep: a window on a sweep folder; a run opens here with its parameters.
  connect(file->addAction("Open a s&weep folder..."), &QAction::triggered, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Open a sweep folder (monoscope-cli sweep --out DIR)");
    auto* w = new widgets::SweepView(this);
    w->setWindowFlag(Qt::Window);
    w->setAttribute(Qt::WA_DeleteOnClose);
    QString why;
    if (dir.isEmpty() || !w->openFolder(dir, &why)) {
      if (!dir.isEmpty()) QMessageBox::warning(this, "Sweep", why);
      delete w;
      return;
    }
    connect(w, &widgets::SweepView::openRunRequested, this, [this](const QString& log, const QString& params) {
      QString why2;
      if (loadParams(params, &why2)) openPath(log);
      else QMessageBox::warning(this, "Sweep", why2);
    });
    w->setWindowTitle("Sweep: " + dir);
    w->resize(1000, 600);
    w->show();
  });
  recentMenu_ = file->addMenu("&Recent");
  rebuildRecentMenu();
  file->addSeparator();
  auto* load = file->addAction("&Load parameters...");
  load->setShortcut(QKeySequence("Ctrl+L"));
  connect(load, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Load parameters", QString(), "Parameter files (*.json)");
    if (path.isEmpty()) return;
    QString why;
    if (!loadParams(path, &why)) QMessageBox::warning(this, "Load parameters", why);
  });
  auto* save = file->addAction("&Save parameters...");
  save->setShortcut(QKeySequence::Save);
  connect(save, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Save parameters", "params.json", "Parameter files (*.json)");
    if (path.isEmpty()) return;
    QString why;
    if (!saveParams(path, &why)) QMessageBox::warning(this, "Save parameters", why);
  });
  auto* exp = file->addMenu("&Export");
  const std::pair<const char*, const char*> kinds[] = {
      {"tum", "Estimated trajectory (TUM)..."}, {"kitti", "Estimated trajectory (KITTI)..."},
      {"map", "Landmark map..."}, {"metrics", "Per-frame metrics (CSV)..."}};
  for (const auto& [kind, label] : kinds) {
    const QString k = kind;
    connect(exp->addAction(label), &QAction::triggered, this, [this, k] {
      const QString path = QFileDialog::getSaveFileName(this, "Export", "monoscope-" + k +
                                                        (k == "metrics" ? ".csv" : ".txt"));
      if (path.isEmpty()) return;
      QString why;
      if (!exportData(k, path, &why)) QMessageBox::warning(this, "Export", why);
    });
  }
  auto* shot = file->addAction("Save a screenshot of the current &view...");
  connect(shot, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Screenshot", "monoscope.png", "PNG (*.png)");
    if (path.isEmpty()) return;
    QString name = "window";
    for (const auto& r : rows_)
      if (r.place == Place::Tab && r.page == views_->currentWidget()) name = r.name;
    if (!grabView(name).save(path, "PNG")) QMessageBox::warning(this, "Screenshot", "Cannot write " + path);
  });
  file->addSeparator();
  auto* quit = file->addAction("&Quit");
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);

  auto* view = menuBar()->addMenu("&View");
  // The image view's comparison overlay: none, nearest neighbour or ratio test.
  auto* cmpGroup = new QActionGroup(this);
  const std::pair<const char*, const char*> cmps[] = {
      {"", "&No comparison overlay"}, {"nn", "Overlay the &nearest-neighbour matches"},
      {"ratio", "Overlay the &ratio-test matches"}};
  for (const auto& [matcher, label] : cmps) {
    auto* a = view->addAction(label);
    a->setCheckable(true);
    a->setChecked(*matcher == 0);
    cmpGroup->addAction(a);
    const QString mt = matcher;
    connect(a, &QAction::triggered, this, [this, mt] { setComparison(mt); });
  }
  view->addSeparator();
  auto* threeD = view->addAction("Map in &3-D");
  threeD->setCheckable(true);
  connect(threeD, &QAction::toggled, mapView(), &widgets::MapView::set3d);
  for (auto* d : findChildren<QDockWidget*>()) view->addAction(d->toggleViewAction());

  auto* help = menuBar()->addMenu("&Help");
  connect(help->addAction("&About Monoscope"), &QAction::triggered, this, [this] {
    QMessageBox::about(this, "About Monoscope",
                       "Monoscope: localization and SLAM with a single perspective camera.");
  });
}

void MainWindow::onParamsChanged(const QString& name) {
  syncEstimatorBox();
  const auto* d = params().table().find(name.toStdString());
  status_->setText(name + " = " + QString::fromStdString(d->format(params().raw(name.toStdString()))));
  previewUpdate_.request();   // coalesced: many edits, one resample and one render
  sessionUpdate_.request();   // coalesced re-run of the open session
  autosave();
  updateTitle();
}

bool MainWindow::paramsModified() const { return params() != savedParams_; }

void MainWindow::updateTitle() {
  QString t = "Monoscope";
  if (dataset_) t += " - " + QString::fromStdString(dataset_->name());
  if (paramsModified()) t += "  [parameters modified]";
  setWindowTitle(t);
}

void MainWindow::updatePreview() { preview_->setPreview(sampleMotionPreview(params())); }

void MainWindow::setParams(const ParamSet& p) {
  panel_->setParams(p);
  syncEstimatorBox();
  previewUpdate_.request();
  sessionUpdate_.request();
  autosave();
}

void MainWindow::setRerunFromStart(bool on) { rerunMode_->setCurrentIndex(on ? 1 : 0); }

void MainWindow::openPath(const QString& path) {
  lastError_.clear();
  status_->setText("Opening " + path + " ...");
  // "MRCLAM#robotN" picks the robot over data_robot: the panel, the autosave and saved
  // parameter files then say which robot is open. Out of range, the open names the rule.
  const int robot = splitRobotSuffix(path.toStdString()).second;
  if (robot > 0) {
    ParamSet p = params();
    std::string why;
    if (p.set("data_robot", robot, &why) && p != params()) {
      panel_->setParams(p);
      autosave();
      updateTitle();
    }
  }
  controller_->open(path, params());
}

void MainWindow::openDemo() {
  lastError_.clear();
  status_->setText("Opening the demo log (generated once, then cached) ...");
  // The replay shows no particles: on the demo, MCL is the default that shows something.
  if (params().choice("session_estimator") == "replay") {
    std::string why;
    panel_->setValue("session_estimator", "mcl", &why);
    sessionUpdate_.cancel();
    status_->setText("Opening the demo log with MCL (session_estimator; the replay shows no "
                     "estimator) ...");
  }
  controller_->openDemo(params());
}

void MainWindow::seek(long frame) { controller_->seek(frame); }

void MainWindow::waitIdle() {
  sessionUpdate_.flush();
  controller_->waitIdle();
  viewUpdate_.flush();
}

void MainWindow::onOpened(std::shared_ptr<const Dataset> d, const QString& path) {
  dataset_ = std::move(d);
  datasetPath_ = path;
  result_.reset();
  track_.reset();
  std::vector<double> times;
  times.reserve(dataset_->size());
  for (std::size_t k = 0; k < dataset_->size(); ++k) times.push_back(dataset_->frame(k).t);
  timeline_->setFrames(std::move(times));
  updateTitle();
  QString msg = QString("Opened %1 (%2, %3 frames)")
                    .arg(QString::fromStdString(dataset_->name()))
                    .arg(QString::fromStdString(dataset_->info().format))
                    .arg(dataset_->size());
  if (!dataset_->warnings().empty())
    msg += QString("; %1 warning(s), first: %2").arg(dataset_->warnings().size())
               .arg(QString::fromStdString(dataset_->warnings().front()));
  status_->setText(msg);
  bearingStrip_->setVisible(dataset_->info().has_bearings);
  imageView_->setVisible(dataset_->info().has_images || !dataset_->info().has_bearings);
  if (views_->currentWidget() == preview_) views_->setCurrentWidget(row("map")->page);
  static_cast<widgets::MapView*>(row("map")->widget)->fit();  // another log: frame it
  imageView_->resetView();
  addRecent(path);
}

void MainWindow::onResult(std::shared_ptr<const FrameResult> r,
                          std::shared_ptr<const std::vector<FrameSummary>> track) {
  if (!dataset_ || !r) return;
  result_ = r;
  track_ = std::move(track);
  for (auto& v : rows_) v.stale = true;
  viewUpdate_.request();  // one adaptation of the shown views, however many results come
  if (cancelled_) {
    cancelled_ = false;
    status_->setText(QString("Cancelled: stopped at frame %1 (the results up to it are kept)")
                         .arg(r->frame));
  }
  timeline_->setCurrent(static_cast<long>(r->frame));
}

Comparison MainWindow::comparison() const {
  Comparison c;
  c.matcher = comparison_.isEmpty() ? "nn" : comparison_.toStdString();
  c.ratio = params().real("match_ratio");
  return c;
}

void MainWindow::setComparison(const QString& matcher) {
  comparison_ = matcher;
  if (dataset_ && result_) imageView_->setModel(imageModel(*dataset_, *result_, comparison()));
  imageView_->setShowComparison(!matcher.isEmpty());
}

void MainWindow::onFailed(const QString& msg) {
  lastError_ = msg;
  status_->setText("Error: " + msg);
  if (!headless_) QMessageBox::warning(this, "Monoscope", msg);
}

bool MainWindow::loadParams(const QString& path, QString* why) {
  ParamSet next = params();
  try {
    next.load(path.toStdString());
  } catch (const Error& e) {
    if (why) *why = QString::fromStdString(e.what());
    return false;
  }
  setParams(next);
  savedParams_ = next;
  updateTitle();
  status_->setText("Loaded " + path);
  return true;
}

bool MainWindow::saveParams(const QString& path, QString* why) {
  try {
    params().save(path.toStdString());
  } catch (const Error& e) {
    if (why) *why = QString::fromStdString(e.what());
    return false;
  }
  savedParams_ = params();
  updateTitle();
  status_->setText("Saved " + path);
  return true;
}

bool MainWindow::exportData(const QString& kind, const QString& path, QString* why) {
  waitIdle();
  if (!dataset_ || !result_) {
    if (why) *why = "no log is open";
    return false;
  }
  try {
    const std::string out = path.toStdString();
    std::vector<TimedPose> est;
    if (track_)
      for (const auto& s : *track_)
        if (s.has_estimate) est.push_back({s.time_s, s.estimate});
    if (kind == "tum") {
      writeTumTrajectory(out, est);
    } else if (kind == "kitti") {
      writeKittiTrajectory(out, est);
    } else if (kind == "map") {
      // What the session estimated (SLAM's map at the current frame), else the log's map.
      if (const auto map = result_->estimatedMap()) {
        LandmarkMap lm;
        for (const auto& l : *map) {
          Landmark x;
          x.id = l.id;
          x.position = l.position;
          x.position_sd = l.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
          lm.landmarks.push_back(x);
        }
        std::sort(lm.landmarks.begin(), lm.landmarks.end(),
                  [](const Landmark& a, const Landmark& b) { return a.id < b.id; });
        lm.write(out);
      } else {
        if (!dataset_->landmarks()) throw Error("this log has no landmark map and the estimator builds none");
        dataset_->landmarks()->write(out);
      }
    } else if (kind == "metrics") {
      // One column per metric and per stage timing seen in any frame (empty where absent).
      std::vector<std::string> metrics, stages;
      auto note = [](std::vector<std::string>& names, const std::string& n) {
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
      };
      if (track_)
        for (const auto& s : *track_) {
          for (const auto& [n, v] : s.metrics) note(metrics, n);
          for (const auto& [n, v] : s.timings_ms) note(stages, n);
        }
      std::ostringstream f;
      f << "frame,t_s,est_x_m,est_y_m,est_beta_rad,gt_x_m,gt_y_m,gt_beta_rad";
      for (const auto& n : metrics) f << "," << n;
      for (const auto& n : stages) f << ",time_" << n << "_ms";
      f << "\n";
      f.precision(10);
      auto value = [&f](const std::vector<std::pair<std::string, double>>& kv, const std::string& n) {
        f << ",";
        for (const auto& [k, v] : kv)
          if (k == n) {
            f << v;
            return;
          }
      };
      if (track_)
        for (const auto& s : *track_) {
          const Frame& fr = dataset_->frame(s.frame);
          const Pose2& p = s.estimate;
          f << s.frame << "," << fr.t << "," << p.x << "," << p.y << "," << p.beta;
          if (fr.ground_truth) f << "," << fr.ground_truth->x << "," << fr.ground_truth->y << "," << fr.ground_truth->beta;
          else f << ",,,";
          for (const auto& n : metrics) value(s.metrics, n);
          for (const auto& n : stages) value(s.timings_ms, n);
          f << "\n";
        }
      // QSaveFile: a temporary, renamed when complete; a failed write leaves no half file.
      QSaveFile file(path);
      const std::string bytes = f.str();
      if (!file.open(QIODevice::WriteOnly) ||
          file.write(bytes.data(), static_cast<qint64>(bytes.size())) !=
              static_cast<qint64>(bytes.size()) ||
          !file.commit())
        throw Error(out + ": cannot write: " + file.errorString().toStdString());
    } else {
      throw Error("unknown export '" + kind.toStdString() + "'");
    }
    params().save(out + ".params.json");  // every export records the parameters it used
  } catch (const Error& e) {
    if (why) *why = QString::fromStdString(e.what());
    return false;
  }
  status_->setText("Exported " + path);
  return true;
}

void MainWindow::autosave() {
  if (autosavePath_.isEmpty()) return;
  QDir().mkpath(QFileInfo(autosavePath_).absolutePath());
  try {
    params().save(autosavePath_.toStdString());
  } catch (const Error& e) {
    status_->setText(QString("Could not keep the parameters: ") + e.what());
  }
}

void MainWindow::addRecent(const QString& path) {
  if (!keepRecent_) return;
  QSettings s;
  QStringList list = s.value("recent").toStringList();
  list.removeAll(path);
  list.prepend(path);
  while (list.size() > 8) list.removeLast();
  s.setValue("recent", list);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  recentMenu_->clear();
  const QStringList list = keepRecent_ ? QSettings().value("recent").toStringList() : QStringList();
  for (const auto& p : list) connect(recentMenu_->addAction(p), &QAction::triggered, this, [this, p] { openPath(p); });
  recentMenu_->setEnabled(!list.isEmpty());
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
  for (const auto& url : e->mimeData()->urls())
    if (url.isLocalFile()) {
      openPath(url.toLocalFile());
      break;
    }
}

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
