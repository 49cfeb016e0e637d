#include "main_window.h"

#include <QComboBox>
#include <QDockWidget>
#include <QLabel>
#include <QMessageBox>
#include <QProgressBar>
#include <QCloseEvent>
#include <QSettings>
#include <QSignalBlocker>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include "monoscope/error.h"
#include "monoscope/preview.h"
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
    progress_->setFormat(what + ": %v of %m frames");
  });
  connect(controller_, &SessionController::busyChanged, this, [this](bool busy) {
    cancel_->setEnabled(busy);
    if (busy) return;
    progress_->setVisible(false);
    if (cancelled_) {  // cancelled before any frame was shown (opening, generating the demo)
      cancelled_ = false;
      status_->setText(dataset_ && result_ ? QString("Cancelled: still at frame %1").arg(result_->frame)
                                           : QString("Cancelled: no log is open"));
    }
  });
  buildShortcuts();
  syncEstimatorBox();
  if (keepRecent_) restoreLayout();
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

MainWindow::~MainWindow() {
  // The docked views first, while the window is whole: a VTK view in a dock that was shown
  // otherwise leaves a timer that fires on freed memory after the window is gone.
  for (auto& r : rows_)
    if (r.place == Place::Dock) delete r.page;
}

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
  status_->setObjectName("status");
  statusBar()->addWidget(status_, 1);
  progress_ = new QProgressBar(this);
  progress_->setObjectName("progress");
  progress_->setMaximumWidth(240);
  progress_->setVisible(false);
  statusBar()->addPermanentWidget(progress_);
  cancel_ = new QToolButton(this);
  cancel_->setObjectName("cancel");
  cancel_->setToolTip("Stop the running work at the next frame (the status bar says where)");
  cancel_->setText("Cancel");
  cancel_->setEnabled(false);
  statusBar()->addPermanentWidget(cancel_);
  connect(cancel_, &QToolButton::clicked, this, [this] {
    cancelled_ = true;
    controller_->cancel();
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

long MainWindow::stopForSignal() {
  sessionUpdate_.cancel();  // a pending re-run is not started: the autosave keeps its values
  controller_->stop();
  controller_->waitIdle();
  autosave();
  const long k = result_ ? static_cast<long>(result_->frame) : -1;
  status_->setText(QString("Stopped by a signal at frame %1").arg(k));
  close();
  return k;
}

void MainWindow::onFailed(const QString& msg) {
  lastError_ = msg;
  status_->setText("Error: " + msg);
  if (!headless_) QMessageBox::warning(this, "Monoscope", msg);
}

}  // namespace monoscope::gui
