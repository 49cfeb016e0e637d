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
#include <QHBoxLayout>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QProgressBar>
#include <QSettings>
#include <QSignalBlocker>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include <fstream>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/preview.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/motion_preview_view.h"
#include "monoscope_widgets/param_panel.h"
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
}

MainWindow::~MainWindow() = default;

const std::vector<MainWindow::ViewSpec>& MainWindow::viewSpecs() {
  // One row per view, in tab order (the image pane first). `make` creates the view under the
  // parent and returns its row: the page, the widget grabbed and the adapter.
  static const std::vector<ViewSpec> specs = {
      {"image", "", [](MainWindow& w, QWidget* parent) {
         // The image with its overlays, and the bearing strip for bearing-only logs.
         auto* left = new QWidget(parent);
         auto* lcol = new QVBoxLayout(left);
         lcol->setContentsMargins(0, 0, 0, 0);
         w.imageView_ = new widgets::ImageView(left);
         w.imageView_->setObjectName("imageView");
         w.bearingStrip_ = new widgets::BearingStrip(left);
         w.bearingStrip_->setObjectName("bearingStrip");
         lcol->addWidget(w.imageView_, 1);
         lcol->addWidget(w.bearingStrip_);
         return ViewRow{{}, {}, left, w.imageView_, [&w] {
                          w.imageView_->setModel(imageModel(*w.dataset_, *w.result_, w.comparison()));
                          w.bearingStrip_->setModel(bearingModel(*w.dataset_, *w.result_));
                        }};
       }},
      {"preview", "Motion preview", [](MainWindow& w, QWidget* parent) {
         w.preview_ = new widgets::MotionPreviewView(parent);
         w.preview_->setObjectName("motionPreview");
         return ViewRow{{}, {}, w.preview_, w.preview_, {}};  // follows the parameters only
       }},
      {"map", "Map", [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::MapView(parent);
         return ViewRow{{}, {}, v, v, [&w, v] { v->setModel(mapModel(*w.dataset_, *w.result_, *w.track_)); }};
       }},
      {"particles", "Particles", [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::ParticleHistogramView(parent);
         return ViewRow{{}, {}, v, v,
                        [&w, v] { v->setModel(particleModel(*w.dataset_, *w.result_, *w.track_)); }};
       }},
      {"landmark-histogram", "Landmark histogram", [](MainWindow& w, QWidget* parent) {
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
         return ViewRow{{}, {}, page, w.depthView_, [&w] {
                          w.depthView_->setModel(depthModel(*w.result_, w.selectedCandidate_));
                          w.fillCandidateBox();
                        }};
       }},
      {"assignment", "Assignment", [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::AssignmentView(parent);
         return ViewRow{{}, {}, v, v, [&w, v] { v->setModel(assignmentModel(*w.result_)); }};
       }},
      {"correction", "Odometry correction", [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::SeriesView(parent);
         v->setObjectName("correctionView");
         v->setModel(correctionModel({}, -1));
         return ViewRow{{}, {}, v, v, [&w, v] {
                          v->setModel(correctionModel(*w.track_, static_cast<long>(w.result_->frame)));
                        }};
       }},
      {"islands", "Islands", [](MainWindow& w, QWidget* parent) {
         auto* v = new widgets::SeriesView(parent);
         v->setObjectName("islandView");
         v->setModel(islandModel({}, -1));
         return ViewRow{{}, {}, v, v, [&w, v] {
                          v->setModel(islandModel(*w.track_, static_cast<long>(w.result_->frame)));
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
  return r.title.isEmpty() || views_->currentWidget() == r.page;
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
    const bool pane = *spec.title == 0;
    ViewRow r = spec.make(*this, pane ? static_cast<QWidget*>(split) : views_);
    r.name = spec.name;
    r.title = spec.title;
    if (!pane) views_->addTab(r.page, r.title);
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
  connect(cancel_, &QToolButton::clicked, controller_, &SessionController::cancel);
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
      if (!r.title.isEmpty() && r.page == views_->currentWidget()) name = r.name;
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
  addRecent(path);
}

void MainWindow::onResult(std::shared_ptr<const FrameResult> r,
                          std::shared_ptr<const std::vector<FrameSummary>> track) {
  if (!dataset_ || !r) return;
  result_ = r;
  track_ = std::move(track);
  for (auto& v : rows_) v.stale = true;
  viewUpdate_.request();  // one adaptation of the shown views, however many results come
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
      if (!dataset_->landmarks()) throw Error("this log has no landmark map");
      dataset_->landmarks()->write(out);
    } else if (kind == "metrics") {
      std::ofstream f(out);
      if (!f) throw Error(out + ": cannot write");
      f << "frame,t_s,est_x_m,est_y_m,est_beta_rad,gt_x_m,gt_y_m,gt_beta_rad\n";
      f.precision(10);
      if (track_)
        for (const auto& s : *track_) {
          const Frame& fr = dataset_->frame(s.frame);
          const Pose2& p = s.estimate;
          f << s.frame << "," << fr.t << "," << p.x << "," << p.y << "," << p.beta;
          if (fr.ground_truth) f << "," << fr.ground_truth->x << "," << fr.ground_truth->y << "," << fr.ground_truth->beta;
          else f << ",,,";
          f << "\n";
        }
      if (!f) throw Error(out + ": write failed");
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

QImage MainWindow::grabView(const QString& view) {
  waitIdle();
  previewUpdate_.flush();
  for (auto* v : findChildren<widgets::VtkView*>()) v->flushRender();
  QApplication::processEvents();
  ViewRow* r = row(view);
  if (!r) return grab().toImage();
  if (!r->title.isEmpty()) {
    views_->setCurrentWidget(r->page);
    QApplication::processEvents();
  }
  adapt(*r);
  if (auto* v = qobject_cast<widgets::VtkView*>(r->widget)) return v->grabView();
  return r->widget->grab().toImage();
}

}  // namespace monoscope::gui
