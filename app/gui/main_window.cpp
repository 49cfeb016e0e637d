#include "main_window.h"

#include <QAction>
#include <QApplication>
#include <QDir>
#include <QDockWidget>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QSlider>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QToolButton>
#include <QVBoxLayout>

#include "monoscope/error.h"
#include "monoscope/preview.h"
#include "monoscope_widgets/motion_preview_view.h"
#include "monoscope_widgets/param_panel.h"

namespace monoscope::gui {

namespace {
QLabel* placeholder(const QString& text, QWidget* parent) {
  auto* l = new QLabel(text, parent);
  l->setAlignment(Qt::AlignCenter);
  l->setWordWrap(true);
  l->setMinimumSize(160, 120);
  l->setStyleSheet("QLabel { color: #666; background: #f4f4f2; border: 1px solid #ddd; }");
  return l;
}
}  // namespace

MainWindow::MainWindow(const ParamSet& initial, QString autosavePath, QWidget* parent)
    : QMainWindow(parent),
      previewUpdate_([this] { updatePreview(); }, 30, this),
      autosavePath_(std::move(autosavePath)) {
  buildUi();
  panel_->setParams(initial);
  updatePreview();
}

MainWindow::~MainWindow() = default;

const ParamSet& MainWindow::params() const { return panel_->params(); }

void MainWindow::buildUi() {
  setWindowTitle("Monoscope");
  setObjectName("MainWindow");

  // Centre: the image pane beside the view tabs.
  auto* split = new QSplitter(Qt::Horizontal, this);
  imagePane_ = placeholder("Image\n\nNo log is open.", split);
  imagePane_->setObjectName("imagePane");
  views_ = new QTabWidget(split);
  views_->setObjectName("views");
  preview_ = new widgets::MotionPreviewView(views_);
  preview_->setObjectName("motionPreview");
  views_->addTab(preview_, "Motion preview");
  views_->addTab(placeholder("Particle and landmark histograms", views_), "Histograms");
  views_->addTab(placeholder("Map: particles, landmarks, trajectories", views_), "Map");
  split->addWidget(imagePane_);
  split->addWidget(views_);
  split->setStretchFactor(0, 1);
  split->setStretchFactor(1, 1);
  setCentralWidget(split);

  // Right: the parameter panel, generated from the parameter table.
  auto* pdock = new QDockWidget("Parameters", this);
  pdock->setObjectName("parametersDock");
  pdock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  panel_ = new widgets::ParamPanel(pdock);
  panel_->setMinimumWidth(280);
  pdock->setWidget(panel_);
  addDockWidget(Qt::RightDockWidgetArea, pdock);
  connect(panel_, &widgets::ParamPanel::paramsChanged, this,
          [this](const ParamSet&, const QString& name) { onParamsChanged(name); });

  // Bottom: the timeline (live once a log is open).
  auto* tdock = new QDockWidget("Timeline", this);
  tdock->setObjectName("timelineDock");
  tdock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  auto* tl = new QWidget(tdock);
  auto* row = new QHBoxLayout(tl);
  for (const char* t : {"|<", "<", ">", ">|"}) {
    auto* b = new QToolButton(tl);
    b->setText(t);
    b->setEnabled(false);
    row->addWidget(b);
  }
  auto* slider = new QSlider(Qt::Horizontal, tl);
  slider->setEnabled(false);
  row->addWidget(slider, 1);
  row->addWidget(new QLabel("no log", tl));
  tdock->setWidget(tl);
  addDockWidget(Qt::BottomDockWidgetArea, tdock);

  // Menus.
  auto* file = menuBar()->addMenu("&File");
  auto* load = file->addAction("&Load parameters...");
  load->setShortcut(QKeySequence("Ctrl+L"));
  connect(load, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Load parameters", QString(),
                                                      "Parameter files (*.json)");
    if (path.isEmpty()) return;
    QString why;
    if (!loadParams(path, &why)) QMessageBox::warning(this, "Load parameters", why);
  });
  auto* save = file->addAction("&Save parameters...");
  save->setShortcut(QKeySequence::Save);
  connect(save, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Save parameters", "params.json",
                                                      "Parameter files (*.json)");
    if (path.isEmpty()) return;
    QString why;
    if (!saveParams(path, &why)) QMessageBox::warning(this, "Save parameters", why);
  });
  file->addSeparator();
  auto* quit = file->addAction("&Quit");
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);
  auto* view = menuBar()->addMenu("&View");
  view->addAction(pdock->toggleViewAction());
  view->addAction(tdock->toggleViewAction());
  auto* help = menuBar()->addMenu("&Help");
  connect(help->addAction("&About Monoscope"), &QAction::triggered, this, [this] {
    QMessageBox::about(this, "About Monoscope",
                       "Monoscope: localization and SLAM with a single perspective camera.");
  });
  statusBar()->showMessage("Ready");
}

void MainWindow::onParamsChanged(const QString& name) {
  statusBar()->showMessage(name + " = " +
                           QString::fromStdString(params().table().find(name.toStdString())->format(
                               params().raw(name.toStdString()))));
  previewUpdate_.request();  // coalesced: many edits, one resample and one render
  autosave();
}

void MainWindow::updatePreview() { preview_->setPreview(sampleMotionPreview(params())); }

void MainWindow::setParams(const ParamSet& p) {
  panel_->setParams(p);
  previewUpdate_.request();
  autosave();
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
  statusBar()->showMessage("Loaded " + path);
  return true;
}

bool MainWindow::saveParams(const QString& path, QString* why) {
  try {
    params().save(path.toStdString());
  } catch (const Error& e) {
    if (why) *why = QString::fromStdString(e.what());
    return false;
  }
  statusBar()->showMessage("Saved " + path);
  return true;
}

void MainWindow::autosave() {
  if (autosavePath_.isEmpty()) return;
  QDir().mkpath(QFileInfo(autosavePath_).absolutePath());
  try {
    params().save(autosavePath_.toStdString());
  } catch (const Error& e) {
    statusBar()->showMessage(QString("Could not keep the parameters: ") + e.what());
  }
}

QImage MainWindow::grabWindow() {
  previewUpdate_.flush();
  preview_->flushRender();
  QApplication::processEvents();
  return grab().toImage();
}

}  // namespace monoscope::gui
