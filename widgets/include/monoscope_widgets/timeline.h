// The timeline: first / previous / play-pause / next / last, a slider, a frame box, jump to a
// time, and a speed control. Keyboard: Left/Right step, Home/End, Space plays or pauses,
// PgUp/PgDown jump 10 frames. It only requests; the owner seeks and then calls setCurrent().
// While playing it requests the next frame only after the previous one was shown, so a slow
// estimator never queues up work.
#pragma once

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

 signals:
  void seekRequested(long frame);

 protected:
  void keyPressEvent(QKeyEvent* e) override;

 private:
  void request(long frame);
  void tick();
  void updateLabels();
  std::vector<double> times_;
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
