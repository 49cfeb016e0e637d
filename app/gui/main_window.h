// The main window: wires the views to core. It owns no estimator logic and draws nothing
// itself: the panes are widgets from widgets/, fed with core's result structs.
#pragma once

#include <QImage>
#include <QMainWindow>
#include <QString>

#include "monoscope/params.h"
#include "monoscope_widgets/render_coalescer.h"

class QLabel;
class QTabWidget;
class QSlider;
class QDockWidget;

namespace monoscope::widgets {
class ParamPanel;
class MotionPreviewView;
}  // namespace monoscope::widgets

namespace monoscope::gui {

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  // autosavePath: where the current parameters are kept between runs ("" = not kept;
  // headless runs and tests pass "").
  explicit MainWindow(const ParamSet& initial, QString autosavePath = {},
                      QWidget* parent = nullptr);
  ~MainWindow() override;

  widgets::ParamPanel* paramPanel() const { return panel_; }
  widgets::MotionPreviewView* previewView() const { return preview_; }
  const ParamSet& params() const;
  void setParams(const ParamSet& p);

  // Finishes pending work and renders, then grabs the whole window.
  QImage grabWindow();
  // Loads a parameter file; on error shows nothing and returns false with why (the current
  // parameters stay as they were).
  bool loadParams(const QString& path, QString* why);
  bool saveParams(const QString& path, QString* why);

 private:
  void buildUi();
  void onParamsChanged(const QString& name);
  void updatePreview();
  void autosave();

  widgets::ParamPanel* panel_ = nullptr;
  widgets::MotionPreviewView* preview_ = nullptr;
  QTabWidget* views_ = nullptr;
  QLabel* imagePane_ = nullptr;
  widgets::Coalescer previewUpdate_;
  QString autosavePath_;
};

}  // namespace monoscope::gui
