// Coalesces many change notifications into one piece of work on the next event-loop pass
// (as CTK does for renders): views call request() on every change and do the work in the
// callback, never on every keystroke.
#pragma once

#include <functional>

#include <QObject>
#include <QTimer>

namespace monoscope::widgets {

class Coalescer : public QObject {
  Q_OBJECT
 public:
  // delayMs: how long to wait for more requests before running (0 = next event-loop pass).
  Coalescer(std::function<void()> work, int delayMs, QObject* parent = nullptr);
  void request();
  // Runs pending work now (used before a screenshot).
  void flush();
  bool pending() const { return timer_.isActive(); }
  // Drops pending work.
  void cancel() { timer_.stop(); }
  int runs() const { return runs_; }

 private:
  void run();
  std::function<void()> work_;
  QTimer timer_;
  int runs_ = 0;
};

}  // namespace monoscope::widgets
