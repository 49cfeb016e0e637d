#include "stop_signals.h"

#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstring>

#include <QSocketNotifier>

namespace monoscope::gui {

namespace {
int g_pipe[2] = {-1, -1};
volatile std::sig_atomic_t g_seen = 0;

// Async-signal-safe: write(2), signal(2) and raise(3) only.
extern "C" void onStopSignal(int s) {
  if (g_seen) {
    // The second one: at once, with the signal's own status.
    std::signal(s, SIG_DFL);
    std::raise(s);
    return;
  }
  g_seen = s;
  const unsigned char b = static_cast<unsigned char>(s);
  const ssize_t w = ::write(g_pipe[1], &b, 1);
  (void)w;
}

void setHandler(void (*h)(int)) {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = h;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
}  // namespace

StopSignals::StopSignals(QObject* parent) : QObject(parent) {
  if (::pipe2(g_pipe, O_CLOEXEC | O_NONBLOCK) != 0) return;  // no pipe: Qt's defaults stay
  g_seen = 0;
  notifier_ = new QSocketNotifier(g_pipe[0], QSocketNotifier::Read, this);
  connect(notifier_, &QSocketNotifier::activated, this, &StopSignals::drain);
  setHandler(onStopSignal);
}

StopSignals::~StopSignals() {
  if (!notifier_) return;
  setHandler(SIG_DFL);
  ::close(g_pipe[0]);
  ::close(g_pipe[1]);
  g_pipe[0] = g_pipe[1] = -1;
}

void StopSignals::drain() {
  unsigned char b = 0;
  while (::read(g_pipe[0], &b, 1) == 1)
    if (!signal_) {
      signal_ = b;
      emit received(b);
    }
}

}  // namespace monoscope::gui
