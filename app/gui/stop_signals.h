// SIGINT / SIGTERM for the GUI, as the CLI handles them: the first signal asks the window to
// stop its worker at the next frame boundary and quit (exit status 128 + the signal: 130, 143),
// keeping the user's parameters; a second one ends the process at once.
//
// The handler only writes the signal's number to a pipe (async-signal-safe); a QSocketNotifier
// on the other end emits received() in the event loop, where Qt may be used.
//
//   monoscope::gui::StopSignals stops;   // installs the handlers
//   QObject::connect(&stops, &StopSignals::received, &window, [&](int s) { ... });
#pragma once

#include <QObject>

class QSocketNotifier;

namespace monoscope::gui {

class StopSignals : public QObject {
  Q_OBJECT
 public:
  // Installs the handlers of SIGINT and SIGTERM (one instance per process).
  explicit StopSignals(QObject* parent = nullptr);
  // Restores the default actions.
  ~StopSignals() override;
  // The first signal received (0: none yet).
  int signal() const { return signal_; }

 signals:
  void received(int signal);

 private:
  void drain();
  QSocketNotifier* notifier_ = nullptr;
  int signal_ = 0;
};

}  // namespace monoscope::gui
