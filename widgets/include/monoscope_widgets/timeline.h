// The timeline: first / previous / play-pause / next / last, a slider, a frame box, jump to a
// time, and a speed control. Keyboard: Left/Right step, Home/End, Space plays or pauses,
// PgUp/PgDown jump 10 frames (the main window binds the same keys window-wide). It only
// requests; the owner seeks and then calls setCurrent(). While playing it requests the next
// frame only after the previous one was shown, so a slow estimator never queues up work, and
// it keeps the log's time at the chosen speed on the wall clock: when showing every frame
// would fall behind, it skips to the frame due now and says how many it dropped.
#pragma once

#include <functional>
#include <vector>

#include <QElapsedTimer>
#include <QTimer>
#include <QWidget>

class QSlider;
class QSpinBox;
class QLabel;
class QComboBox;
class QToolButton;
class QLineEdit;

namespace monoscope::widgets {

class Timeline : public QWidget {
  Q_OBJECT
 public:
  explicit Timeline(QWidget* parent = nullptr);
  // Frame times (s); an empty list disables the timeline.
  void setFrames(std::vector<double> times);
  void setCurrent(long frame);
  long current() const { return current_; }
  std::size_t frameCount() const { return times_.size(); }
  bool playing() const { return playing_; }
  void setPlaying(bool on);
  double speed() const;  // playback speed factor; 0 = as fast as possible
  void setSpeed(double factor);  // one of 0.25, 0.5, 1, 2, 4, 8, 0 (max)
  // Requests: frame + delta / a frame (clamped to the log).
  void step(long delta) { request(current_ + delta); }
  void goTo(long frame) { request(frame); }
  // Frames skipped while playing since play started (the info label says so).
  long droppedFrames() const { return dropped_; }
  // The wall clock in seconds (tests give a fake one); default: a steady clock.
  void setClock(std::function<double()> clock) { clock_ = std::move(clock); }

 signals:
  void seekRequested(long frame);

 protected:
  void keyPressEvent(QKeyEvent* e) override;

 private:
  void request(long frame);
  void tick();
  void updateLabels();
  void anchor();
  double wallNow() const;
  std::vector<double> times_;
  std::function<double()> clock_;
  QElapsedTimer wall_;
  double anchorWall_ = 0.0, anchorLog_ = 0.0;  // play started at (wall s, log s)
  long dropped_ = 0;
  long nextFrame_ = -1;  // the frame the pending tick requests
  long current_ = -1;
  bool playing_ = false;
  bool waiting_ = false;  // a play request is in flight
  QTimer playTimer_;
  QToolButton *first_, *prev_, *play_, *next_, *last_;
  QSlider* slider_;
  QSpinBox* frameBox_;
  QLineEdit* timeEdit_;
  QLabel* info_;
  QComboBox* speedBox_;
};

}  // namespace monoscope::widgets
