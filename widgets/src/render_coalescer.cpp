#include "monoscope_widgets/render_coalescer.h"

namespace monoscope::widgets {

Coalescer::Coalescer(std::function<void()> work, int delayMs, QObject* parent)
    : QObject(parent), work_(std::move(work)) {
  timer_.setSingleShot(true);
  timer_.setInterval(delayMs);
  connect(&timer_, &QTimer::timeout, this, &Coalescer::run);
}

void Coalescer::request() {
  if (!timer_.isActive()) timer_.start();
}

void Coalescer::flush() {
  if (timer_.isActive()) {
    timer_.stop();
    run();
  }
}

void Coalescer::run() {
  ++runs_;
  work_();
}

}  // namespace monoscope::widgets
