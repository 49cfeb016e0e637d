// SIGINT / SIGTERM in the GUI, as in the CLI: the worker stops at a frame boundary, the user's
// parameters are kept, the exit status is 130 / 143 (stop_signals.h).
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include <QApplication>
#include <QDir>
#include <QDirIterator>
#include <QElapsedTimer>
#include <QFile>
#include <QProcess>
#include <QThread>
#include <gtest/gtest.h>

#include "gui_test_helpers.h"
#include "main_window.h"
#include "stop_signals.h"
#include "test_support.h"

using namespace monoscope;

namespace {

// True once process `pid` catches signal `sig` (its handler is installed): /proc/PID/status,
// SigCgt. Waiting for this, not for a time, keeps the test independent of machine load.
bool catches(qint64 pid, int sig) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("SigCgt:", 0) == 0) {
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      return (mask >> (sig - 1)) & 1ULL;
    }
  return false;
}

QString findFile(const QString& dir, const QString& name) {
  QDirIterator it(dir, {name}, QDir::Files, QDirIterator::Subdirectories);
  return it.hasNext() ? it.next() : QString();
}

}  // namespace

TEST(GuiSignals, SigintAndSigtermStopTheRunKeepTheParametersAndExit130And143) {
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    const QString config = QString::fromStdString(test::tempDir("config"));
    QProcess p;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.insert("XDG_CONFIG_HOME", config);  // the kept parameters and layout go here
    env.remove("QT_QPA_PLATFORM");
    p.setProcessEnvironment(env);
    // The demo with MCL and many particles: the worker computes ahead for a while.
    p.start(MONOSCOPE_GUI_PATH, {"--demo", "--set", "mcl_particles=4321"});
    ASSERT_TRUE(p.waitForStarted(20000));
    QElapsedTimer t;
    t.start();
    while (!catches(p.processId(), sig) && p.state() == QProcess::Running && t.elapsed() < 60000)
      QThread::msleep(20);
    ASSERT_TRUE(catches(p.processId(), sig)) << "the GUI never installed its handler";
    ASSERT_EQ(::kill(static_cast<pid_t>(p.processId()), sig), 0);
    ASSERT_TRUE(p.waitForFinished(60000)) << "the GUI did not stop";
    const std::string err = p.readAllStandardError().toStdString();
    EXPECT_EQ(p.exitStatus(), QProcess::NormalExit) << err;
    EXPECT_EQ(p.exitCode(), 128 + sig) << err;
    EXPECT_NE(err.find("stopped, at frame"), std::string::npos) << err;
    const QString kept = findFile(config, "last-params.json");
    ASSERT_FALSE(kept.isEmpty()) << "no parameters kept under " << config.toStdString() << "\n" << err;
    EXPECT_NE(test::readFile(kept.toStdString()).find("4321"), std::string::npos);
  }
}

TEST(GuiSignals, TheHandlerOnlyWakesTheEventLoopWhichStopsTheWorker) {
  const std::string dir = test::writeCircleLog(test::tempDir("log"));
  const QString autosave = QString::fromStdString(test::tempDir("kept")) + "/last-params.json";
  ParamSet p;
  p.setOrThrow("mcl_particles", 777.0);
  gui::MainWindow w(p, autosave);
  w.setHeadless(true);
  w.setAttribute(Qt::WA_DontShowOnScreen);
  w.show();
  w.openPath(QString::fromStdString(dir));
  w.waitIdle();
  ASSERT_TRUE(w.dataset());
  gui::StopSignals stops;
  long stoppedAt = -2;
  QObject::connect(&stops, &gui::StopSignals::received, &w, [&](int) { stoppedAt = w.stopForSignal(); });
  w.seek(59);  // a run in the worker when the signal comes (or just done: either is a boundary)
  ASSERT_EQ(::kill(::getpid(), SIGTERM), 0);
  EXPECT_EQ(stoppedAt, -2) << "the handler itself must not touch Qt";
  QElapsedTimer t;
  t.start();
  while (stops.signal() == 0 && t.elapsed() < 30000) QApplication::processEvents(QEventLoop::AllEvents, 10);
  EXPECT_EQ(stops.signal(), SIGTERM);
  ASSERT_GE(stoppedAt, 0);
  EXPECT_LE(stoppedAt, 59);
  EXPECT_EQ(stoppedAt, static_cast<long>(w.result()->frame));
  EXPECT_FALSE(w.isVisible());
  ASSERT_TRUE(QFile::exists(autosave));
  EXPECT_NE(test::readFile(autosave.toStdString()).find("777"), std::string::npos);
  EXPECT_EQ(w.params().integer("mcl_particles"), 777);
}
