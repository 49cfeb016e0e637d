// The main window: wires the views (widgets/) to a session running in a worker thread
// (SessionController). It owns no estimator logic and draws nothing itself: results arrive as
// core's per-frame structs and result_adapters.h turns them into the views' models.
//
// The views are a table (viewSpecs(): one row per view: its name for --view and screenshots,
// its tab title, how to make it, its adapter). A new result marks every view stale; only the
// visible ones are adapted, once per event-loop pass however many results arrived (a
// Coalescer, as CTK coalesces renders); a hidden view catches up when it is shown or asked for.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include <QImage>
#include <QMainWindow>
#include <QString>
#include <QStringList>

#include "monoscope/dataset.h"
#include "monoscope/params.h"
#include "monoscope/session.h"
#include "monoscope_widgets/render_coalescer.h"

class QComboBox;
class QLabel;
class QMenu;
class QProgressBar;
class QTabWidget;
class QToolButton;

namespace monoscope::widgets {
class AssignmentView;
class BearingStrip;
class DepthHistogramView;
class ImageView;
class MapView;
class MotionPreviewView;
class ParamPanel;
class ParticleHistogramView;
class SeriesView;
class Timeline;
}  // namespace monoscope::widgets

namespace monoscope::gui {

class SessionController;
struct Comparison;

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  // autosavePath: where the current parameters are kept between runs ("" = not kept;
  // headless runs and tests pass ""). Same for the recent-files list (`keepRecent`).
  // keepRecent also keeps the window's layout (docks, size, current view) with QSettings.
  explicit MainWindow(const ParamSet& initial, QString autosavePath = {}, bool keepRecent = false,
                      QWidget* parent = nullptr);
  ~MainWindow() override;

  widgets::ParamPanel* paramPanel() const { return panel_; }
  widgets::MotionPreviewView* previewView() const { return preview_; }
  // The views, brought up to date with the current result first (a hidden view is adapted
  // only when shown or asked for).
  widgets::ImageView* imageView();
  widgets::MapView* mapView();
  widgets::ParticleHistogramView* particleView();
  widgets::AssignmentView* assignmentView();
  widgets::DepthHistogramView* depthView();
  QComboBox* candidateBox();
  widgets::SeriesView* correctionView();
  widgets::SeriesView* islandView();
  widgets::SeriesView* seriesView();  // the Plots dock's chart
  QComboBox* seriesChoice();          // its metric
  // The widget of view `name` (viewNames() but "window"), up to date; nullptr if unknown.
  QWidget* view(const QString& name);
  // How many times view `name` was adapted to a result (tests check only visible ones are).
  int viewUpdates(const QString& name) const;
  // The landmark candidate whose depth histogram is shown (-1: automatic); kept across frames
  // until the user picks another, also after it converts (the view then says so).
  void selectCandidate(int id);
  widgets::Timeline* timeline() const { return timeline_; }
  const ParamSet& params() const;
  void setParams(const ParamSet& p);

  // Opens a log (native folder, MRCLAM folder[#robotN], TUM folder, CARMEN file) or the
  // demo. Asynchronous; waitIdle() blocks until done. A failure keeps the previous session and
  // is reported (a message box, or lastError() when headless).
  void openPath(const QString& path);
  void openDemo();
  void seek(long frame);
  void waitIdle();
  QString lastError() const { return lastError_; }
  const std::shared_ptr<const Dataset>& dataset() const { return dataset_; }
  const std::shared_ptr<const FrameResult>& result() const { return result_; }
  // Shows a frame's result (of the open log) in every view: what the session's results go
  // through; tests also give it hand-built results.
  void onResult(std::shared_ptr<const FrameResult> r,
                std::shared_ptr<const std::vector<FrameSummary>> track);
  // True: a parameter change re-runs from the start; false: from the current frame.
  void setRerunFromStart(bool on);
  void setHeadless(bool on) { headless_ = on; }
  // The image view's comparison overlay: "" (none), "nn" or "ratio" (View menu).
  void setComparison(const QString& matcher);

  // Finishes pending work and renders, then grabs the whole window or one view (viewNames()).
  // `size` (a view only): the view is laid out at exactly that size first (--size).
  QImage grabView(const QString& view = "window", QSize size = {});
  static QStringList viewNames();

  bool loadParams(const QString& path, QString* why);
  bool saveParams(const QString& path, QString* why);
  // True when the parameters differ from the last ones loaded or saved (or the start-up ones).
  bool paramsModified() const;

  // Exports of the frames computed so far; each writes `<base>.params.json` beside it with the
  // parameters used. kind: "tum", "kitti" (estimated trajectory), "map" (the landmarks: the
  // session's estimated map when the estimator builds one, else the log's), "metrics"
  // (per-frame CSV: frame, time, estimate, ground truth, every metric and stage timing).
  bool exportData(const QString& kind, const QString& path, QString* why);

  // SIGINT / SIGTERM (stop_signals.h): stops the worker at the next frame boundary (every
  // queued request is dropped), keeps the parameters (the autosave) and closes the window (its
  // layout kept). Returns the frame on screen (-1: none).
  long stopForSignal();

  // The estimator box of the toolbar (session_estimator).
  QComboBox* estimatorBox() const { return estimatorBox_; }

 protected:
  void closeEvent(QCloseEvent* e) override;
  void dragEnterEvent(QDragEnterEvent* e) override;
  void dropEvent(QDropEvent* e) override;

 private:
  // One view of the table: made by its spec, adapted from result_ and track_.
  enum class Place { Pane, Tab, Dock };  // the left pane, a tab, a dock (hidden at first)
  struct ViewRow {
    QString name, title;
    Place place = Place::Tab;
    QWidget* page = nullptr;      // the tab page (or the pane)
    QWidget* widget = nullptr;    // the view itself (grabbed by grabView)
    std::function<void()> adapt;  // fills the view's model; empty = not result-driven
    bool stale = false;
    int updates = 0;
  };
  struct ViewSpec {
    const char* name;
    const char* title;
    Place place;
    std::function<ViewRow(MainWindow& w, QWidget* parent)> make;
  };
  static const std::vector<ViewSpec>& viewSpecs();
  ViewRow* row(const QString& name);
  const ViewRow* row(const QString& name) const;
  bool shown(const ViewRow& r) const;
  void adapt(ViewRow& r);
  void refreshShownViews();

  void buildUi();
  void buildMenus();
  void onParamsChanged(const QString& name);
  void onOpened(std::shared_ptr<const Dataset> d, const QString& path);
  void onFailed(const QString& msg);
  Comparison comparison() const;
  void updatePreview();
  void updateTitle();
  void autosave();
  void addRecent(const QString& path);
  void rebuildRecentMenu();
  void fillCandidateBox();
  void buildShortcuts();
  void syncEstimatorBox();
  void restoreLayout();
  void seekTime(double sinceStart);  // the last frame at or before that time (s from frame 0)

  std::vector<ViewRow> rows_;
  QComboBox* estimatorBox_ = nullptr;
  bool cancelled_ = false;  // the user cancelled: the next result says where it stopped
  widgets::ParamPanel* panel_ = nullptr;
  widgets::MotionPreviewView* preview_ = nullptr;
  widgets::ImageView* imageView_ = nullptr;
  widgets::BearingStrip* bearingStrip_ = nullptr;
  widgets::DepthHistogramView* depthView_ = nullptr;
  QComboBox* candidateBox_ = nullptr;
  int selectedCandidate_ = -1;
  QComboBox* seriesChoice_ = nullptr;
  widgets::Timeline* timeline_ = nullptr;
  QTabWidget* views_ = nullptr;
  QComboBox* rerunMode_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QToolButton* cancel_ = nullptr;
  QLabel* status_ = nullptr;
  QMenu* recentMenu_ = nullptr;
  widgets::Coalescer previewUpdate_;
  widgets::Coalescer sessionUpdate_;
  widgets::Coalescer viewUpdate_;  // adapts the shown views to the latest result
  SessionController* controller_ = nullptr;
  std::shared_ptr<const Dataset> dataset_;
  std::shared_ptr<const FrameResult> result_;
  std::shared_ptr<const std::vector<FrameSummary>> track_;
  QString autosavePath_;
  bool keepRecent_ = false;
  bool headless_ = false;
  QString lastError_;
  QString comparison_;  // "" = no comparison overlay
  QString datasetPath_;
  ParamSet savedParams_;  // the reference for the modified indicator
};

}  // namespace monoscope::gui
