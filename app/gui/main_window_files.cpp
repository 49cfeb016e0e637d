// The main window's files: parameter files, exports, the kept parameters, recent logs, drops.
#include "main_window.h"

#include <QDir>
#include <QDragEnterEvent>
#include <QFileInfo>
#include <QLabel>
#include <QMenu>
#include <QMimeData>
#include <QSaveFile>
#include <QSettings>

#include <algorithm>
#include <sstream>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"

namespace monoscope::gui {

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

}  // namespace monoscope::gui
