#include "monoscope_widgets/timeline.h"

#include <algorithm>
#include <cmath>

#include <QComboBox>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QShortcut>
#include <QSlider>
#include <QSpinBox>
#include <QToolButton>

namespace monoscope::widgets {

Timeline::Timeline(QWidget* parent) : QWidget(parent) {
  setFocusPolicy(Qt::StrongFocus);
  auto* row = new QHBoxLayout(this);
  row->setContentsMargins(4, 2, 4, 2);
  auto button = [&](const char* text, const char* tip, const char* name) {
    auto* b = new QToolButton(this);
    b->setText(text);
    b->setToolTip(tip);
    b->setObjectName(name);
    row->addWidget(b);
    return b;
  };
  first_ = button("|<", "First frame (Home)", "first");
  prev_ = button("<", "Previous frame (Left)", "prev");
  play_ = button("Play", "Play / pause (Space)", "play");
  next_ = button(">", "Next frame (Right)", "next");
  last_ = button(">|", "Last frame (End)", "last");
  slider_ = new QSlider(Qt::Horizontal, this);
  slider_->setObjectName("slider");
  slider_->setTracking(false);  // seek on release, not while dragging through every frame
  row->addWidget(slider_, 1);
  frameBox_ = new QSpinBox(this);
  frameBox_->setObjectName("frame");
  frameBox_->setKeyboardTracking(false);
  frameBox_->setToolTip("Jump to a frame");
  row->addWidget(frameBox_);
  timeEdit_ = new QLineEdit(this);
  timeEdit_->setObjectName("time");
  timeEdit_->setPlaceholderText("t [s]");
  timeEdit_->setToolTip("Jump to a time (seconds, as in the log)");
  timeEdit_->setMaximumWidth(110);
  row->addWidget(timeEdit_);
  speedBox_ = new QComboBox(this);
  speedBox_->setObjectName("speed");
  for (const char* s : {"0.25x", "0.5x", "1x", "2x", "4x", "8x", "max"}) speedBox_->addItem(s);
  speedBox_->setCurrentIndex(2);
  row->addWidget(speedBox_);
  info_ = new QLabel(this);
  info_->setObjectName("info");
  info_->setMinimumWidth(140);
  row->addWidget(info_);

  connect(first_, &QToolButton::clicked, this, [this] { request(0); });
  connect(prev_, &QToolButton::clicked, this, [this] { request(current_ - 1); });
  connect(next_, &QToolButton::clicked, this, [this] { request(current_ + 1); });
  connect(last_, &QToolButton::clicked, this, [this] { request(static_cast<long>(times_.size()) - 1); });
  connect(play_, &QToolButton::clicked, this, [this] { setPlaying(!playing_); });
  connect(slider_, &QSlider::valueChanged, this, [this](int v) { request(v); });
  connect(frameBox_, QOverload<int>::of(&QSpinBox::valueChanged), this, [this](int v) { request(v); });
  connect(timeEdit_, &QLineEdit::returnPressed, this, [this] {
    bool ok = false;
    const double t = timeEdit_->text().toDouble(&ok);
    if (!ok || times_.empty()) return;
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);
    request(it == times_.begin() ? 0 : static_cast<long>(it - times_.begin()) - 1);
  });
  connect(speedBox_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this] { anchor(); });
  wall_.start();
  playTimer_.setSingleShot(true);
  connect(&playTimer_, &QTimer::timeout, this, &Timeline::tick);
  setFrames({});
}

void Timeline::setFrames(std::vector<double> times) {
  times_ = std::move(times);
  setPlaying(false);
  const bool on = !times_.empty();
  for (QWidget* w : std::initializer_list<QWidget*>{first_, prev_, play_, next_, last_, slider_,
                                                    frameBox_, timeEdit_, speedBox_})
    w->setEnabled(on);
  const QSignalBlocker b1(slider_), b2(frameBox_);
  slider_->setRange(0, on ? static_cast<int>(times_.size()) - 1 : 0);
  frameBox_->setRange(0, on ? static_cast<int>(times_.size()) - 1 : 0);
  current_ = -1;
  updateLabels();
}

void Timeline::setCurrent(long frame) {
  current_ = frame;
  waiting_ = false;
  {
    const QSignalBlocker b1(slider_), b2(frameBox_);
    slider_->setValue(static_cast<int>(std::max(0L, frame)));
    frameBox_->setValue(static_cast<int>(std::max(0L, frame)));
  }
  updateLabels();
  if (playing_) {
    const long n = static_cast<long>(times_.size());
    if (current_ + 1 >= n) {
      setPlaying(false);
      return;
    }
    // The frame due now on the wall clock (at least the next one): skipping the ones between
    // keeps real time when showing each frame takes longer than the log's own step.
    const double sp = speed();
    nextFrame_ = current_ + 1;
    int ms = 0;
    if (sp > 0) {
      const double logNow = anchorLog_ + sp * (wallNow() - anchorWall_);
      const long due = static_cast<long>(std::upper_bound(times_.begin(), times_.end(), logNow) -
                                         times_.begin()) - 1;
      if (due > nextFrame_) {
        dropped_ += std::min(due, n - 1) - nextFrame_;
        nextFrame_ = std::min(due, n - 1);
      }
      const double wait = (times_[static_cast<std::size_t>(nextFrame_)] - anchorLog_) / sp -
                          (wallNow() - anchorWall_);
      ms = static_cast<int>(std::clamp(1000.0 * wait, 0.0, 2000.0));
    }
    updateLabels();
    playTimer_.start(ms);
  }
}

void Timeline::setSpeed(double factor) {
  static const double v[] = {0.25, 0.5, 1, 2, 4, 8, 0};
  for (int i = 0; i < 7; ++i)
    if (v[i] == factor) speedBox_->setCurrentIndex(i);
}

double Timeline::wallNow() const { return clock_ ? clock_() : 1e-3 * static_cast<double>(wall_.elapsed()); }

// Play time restarts from the current frame (play pressed, speed changed).
void Timeline::anchor() {
  anchorWall_ = wallNow();
  anchorLog_ = times_.empty() ? 0.0 : times_[static_cast<std::size_t>(std::max(0L, current_))];
}

double Timeline::speed() const {
  static const double v[] = {0.25, 0.5, 1, 2, 4, 8, 0};
  return v[std::clamp(speedBox_->currentIndex(), 0, 6)];
}

void Timeline::setPlaying(bool on) {
  if (on && times_.empty()) on = false;
  if (on && !playing_) {
    anchor();
    dropped_ = 0;
    nextFrame_ = current_ + 1;
  }
  playing_ = on;
  play_->setText(on ? "Pause" : "Play");
  if (on && !waiting_) playTimer_.start(0);
  if (!on) playTimer_.stop();
}

void Timeline::tick() {
  if (!playing_ || waiting_) return;
  if (current_ + 1 >= static_cast<long>(times_.size())) {
    setPlaying(false);
    return;
  }
  waiting_ = true;
  emit seekRequested(std::max(nextFrame_, current_ + 1));
}

void Timeline::request(long frame) {
  if (times_.empty()) return;
  frame = std::clamp(frame, 0L, static_cast<long>(times_.size()) - 1);
  if (frame == current_) return;
  emit seekRequested(frame);
}

void Timeline::updateLabels() {
  if (times_.empty()) {
    info_->setText("no log");
    return;
  }
  const double t = current_ >= 0 ? times_[static_cast<std::size_t>(current_)] : times_.front();
  QString text = QString("frame %1 / %2   t = %3 s")
                     .arg(current_ < 0 ? 0 : current_)
                     .arg(times_.size() - 1)
                     .arg(t - times_.front(), 0, 'f', 2);
  if (dropped_ > 0) text += QString("   %1 frames dropped to keep up").arg(dropped_);
  info_->setText(text);
}

void Timeline::keyPressEvent(QKeyEvent* e) {
  switch (e->key()) {
    case Qt::Key_Left: request(current_ - 1); break;
    case Qt::Key_Right: request(current_ + 1); break;
    case Qt::Key_Home: request(0); break;
    case Qt::Key_End: request(static_cast<long>(times_.size()) - 1); break;
    case Qt::Key_PageUp: request(current_ - 10); break;
    case Qt::Key_PageDown: request(current_ + 10); break;
    case Qt::Key_Space: setPlaying(!playing_); break;
    default: QWidget::keyPressEvent(e); return;
  }
  e->accept();
}

}  // namespace monoscope::widgets
