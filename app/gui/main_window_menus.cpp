// The main window's menus and window-wide shortcuts.
#include "main_window.h"

#include <QAction>
#include <QActionGroup>
#include <QDockWidget>
#include <QFileDialog>
#include <QMenuBar>
#include <QMessageBox>
#include <QShortcut>
#include <QTabWidget>

#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/sweep_view.h"
#include "monoscope_widgets/timeline.h"

namespace monoscope::gui {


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

}  // namespace monoscope::gui
