// monoscope: the GUI. `monoscope --help` lists the options (`--help-all` Qt's too);
// `monoscope PATH` opens a log; `--offscreen --screenshot FILE` renders the window (or one
// view, --view) headless (under Xvfb) and exits.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <QApplication>
#include <QCommandLineParser>
#include <QDateTime>
#include <QFile>
#include <QMessageBox>
#include <QTimer>
#include <QDir>
#include <QElapsedTimer>
#include <QSettings>
#include <QStandardPaths>
#include <QWindow>

#include "app_setup.h"
#include "stop_signals.h"
#include "main_window.h"
#include "monoscope/error.h"
#include "monoscope/params.h"
#include "monoscope_widgets/motion_preview_view.h"

namespace {

struct Options {
  bool offscreen = false;
  std::string screenshot;
  int width = 1200, height = 800;
  bool sizeGiven = false;
  std::string paramsFile;
  std::vector<std::string> sets;
  std::string dataset;
  bool demo = false;
  long frame = 0;
  std::string view = "window";
};

[[noreturn]] void usageError(const QCommandLineParser& parser, const std::string& msg) {
  std::cerr << "monoscope: " << msg << "\n" << parser.helpText().toStdString();
  std::exit(2);
}

// The command line, parsed with QCommandLineParser before any window exists (so --help,
// --version and usage errors need no display). Qt's own options (-platform, -style, ...) are
// accepted and left to QApplication; --help-all lists them.
Options parse(int argc, char** argv) {
  QCoreApplication pre(argc, argv);
  QCommandLineParser parser;
  parser.setApplicationDescription(
      "Monoscope: localization and SLAM with a single perspective camera.\n"
      "Opens PATH (or --dataset PATH): a native log folder, an MRCLAM folder (PATH#robotN picks\n"
      "the robot), a TUM RGB-D folder or a CARMEN log file.\n"
      "Headless: monoscope --offscreen --screenshot OUT.png [--view NAME] [--size WxH] ...\n"
      "Exit status: 0 ok, 1 error, 2 usage error, 3 no OpenGL context.");
  parser.setSingleDashWordOptionMode(QCommandLineParser::ParseAsLongOptions);
  parser.addHelpOption();
  parser.addVersionOption();
  const QString views = monoscope::gui::MainWindow::viewNames().join("|");
  const QCommandLineOption dataset("dataset", "Open a log (as PATH).", "PATH");
  const QCommandLineOption demo("demo", "Open the simulator's demo log (generated once into the cache).");
  const QCommandLineOption frame("frame", "With --screenshot: run to frame N first (default 0).", "N");
  const QCommandLineOption view("view", "With --screenshot: grab one view (" + views + ") instead of the window.", "NAME");
  const QCommandLineOption params("params", "Load a JSON parameter file (docs/parameters.md).", "FILE");
  const QCommandLineOption set("set", "Override one parameter (repeatable; after --params).", "NAME=VALUE");
  const QCommandLineOption offscreen("offscreen", "Render without showing a window (the VTK views still need an X server: run under xvfb-run).");
  const QCommandLineOption screenshot("screenshot", "Write a PNG of the window (or --view) and exit (0 on success).", "FILE");
  const QCommandLineOption size("size", "Size of the window, or of the view with --view, for --screenshot (default 1200x800).", "WxH");
  for (const auto& o : {dataset, demo, frame, view, params, set, offscreen, screenshot, size}) parser.addOption(o);
  // Qt's standard options: accepted here, consumed by QApplication (listed by --help-all).
  for (const char* q : {"platform", "platformpluginpath", "platformtheme", "plugin", "style",
                        "stylesheet", "display", "geometry", "qwindowgeometry", "qwindowtitle",
                        "qwindowicon", "session", "title", "name"}) {
    QCommandLineOption o(q, "Qt option", "value");
    o.setFlags(QCommandLineOption::HiddenFromHelp);
    parser.addOption(o);
  }
  for (const char* q : {"reverse", "widgetcount", "nograb", "dograb", "sync"}) {
    QCommandLineOption o(q, "Qt option");
    o.setFlags(QCommandLineOption::HiddenFromHelp);
    parser.addOption(o);
  }
  parser.addPositionalArgument("PATH", "The log to open (the desktop file's %f).", "[PATH]");
  if (!parser.parse(pre.arguments())) usageError(parser, parser.errorText().toStdString());
  parser.process(pre.arguments());  // --help, --help-all, --version: print and exit 0

  Options o;
  o.offscreen = parser.isSet(offscreen);
  o.screenshot = parser.value(screenshot).toStdString();
  if (parser.isSet(size)) {
    const std::string s = parser.value(size).toStdString();
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 64 ||
        h < 64 || w > 8192 || h > 8192)
      usageError(parser, "--size must be WxH with 64 <= W, H <= 8192, got '" + s + "'");
    o.width = w;
    o.height = h;
    o.sizeGiven = true;
  }
  o.dataset = parser.value(dataset).toStdString();
  const QStringList pos = parser.positionalArguments();
  if (pos.size() > 1) usageError(parser, "give at most one PATH, got " + std::to_string(pos.size()));
  if (!pos.isEmpty()) {
    if (!o.dataset.empty()) usageError(parser, "give PATH or --dataset PATH, not both");
    o.dataset = pos.front().toStdString();
  }
  o.demo = parser.isSet(demo);
  if (parser.isSet(frame)) {
    const std::string f = parser.value(frame).toStdString();
    char* end = nullptr;
    o.frame = std::strtol(f.c_str(), &end, 10);
    if (f.empty() || *end != '\0' || o.frame < 0)
      usageError(parser, "--frame must be a frame index >= 0, got '" + f + "'");
  }
  if (parser.isSet(view)) {
    o.view = parser.value(view).toStdString();
    if (!monoscope::gui::MainWindow::viewNames().contains(QString::fromStdString(o.view)))
      usageError(parser, "--view must be one of " + views.toStdString() + ", got '" + o.view + "'");
  }
  o.paramsFile = parser.value(params).toStdString();
  for (const auto& v : parser.values(set)) o.sets.push_back(v.toStdString());
  if (!o.dataset.empty() && o.demo) usageError(parser, "give a PATH or --demo, not both");
  if (o.offscreen && o.screenshot.empty())
    usageError(parser, "--offscreen needs --screenshot FILE (there is no window to interact with)");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  QCoreApplication::setApplicationName("monoscope");
  QCoreApplication::setApplicationVersion(MONOSCOPE_VERSION);
  const Options opt = parse(argc, argv);

  // Parameters first: a bad file or --set is a usage error before any window exists.
  monoscope::ParamSet params;
  try {
    if (!opt.paramsFile.empty()) params.load(opt.paramsFile);
  } catch (const monoscope::Error& e) {
    std::cerr << "monoscope: " << e.what() << "\n";
    return 2;
  }
  for (const auto& s : opt.sets) {
    std::string why;
    if (!params.applyOverride(s, &why)) {
      std::cerr << "monoscope: --set " << s << ": " << why << "\n";
      return 2;
    }
  }

  const bool headless = opt.offscreen || !opt.screenshot.empty();
  // --offscreen: the window is rendered but never mapped on screen. Under an X server we keep
  // the xcb platform and set Qt::WA_DontShowOnScreen: Qt's "offscreen" platform gives VTK a
  // GL context too, but there VTK drops blended geometry (text, translucent actors). Without an
  // X server there is no GL for VTK at all (Debian's VTK is built for GLX only), and the probe
  // below says so.
  if (opt.offscreen && qgetenv("DISPLAY").isEmpty()) qputenv("QT_QPA_PLATFORM", "offscreen");
  if (headless) qputenv("QT_SCALE_FACTOR", "1");
  monoscope::gui::prepareGraphics(headless);
  QApplication app(argc, argv);
  QApplication::setApplicationName("monoscope");
  QApplication::setOrganizationDomain("monoscope.github.io");
  QApplication::setDesktopFileName("io.github.monoscope.Monoscope");
  if (headless) monoscope::gui::pinAppearance(app);

  QString why;
  if (!monoscope::gui::probeOpenGl(&why)) {
    std::cerr << "monoscope: " << why.toStdString() << "\n";
    return 3;
  }

  // Interactive runs keep the user's parameters between sessions; command-line parameters
  // win over the kept ones. Headless runs never read or write them (deterministic output).
  QString autosave, keptWarning;
  if (!headless) {
    autosave = QStandardPaths::writableLocation(QStandardPaths::AppConfigLocation) +
               "/last-params.json";
    if (opt.paramsFile.empty() && opt.sets.empty() && QFile::exists(autosave)) {
      try {
        params.load(autosave.toStdString());
      } catch (const monoscope::Error& e) {
        // A bad kept file must not stop every start, nor be lost: it is set aside (renamed with
        // the time) and the defaults are used.
        const QString aside =
            autosave + ".bad-" + QDateTime::currentDateTime().toString("yyyyMMdd-HHmmss");
        const bool moved = QFile::rename(autosave, aside);
        keptWarning = QString("The parameters kept from the last session could not be read "
                              "(%1); %2. Monoscope starts with the defaults.")
                          .arg(QString::fromStdString(e.what()),
                               moved ? "the file was kept as " + aside : "the file was left in place");
        std::cerr << "monoscope: " << keptWarning.toStdString() << "\n";
        params = monoscope::ParamSet();
      }
    }
  }

  // Interactive: SIGINT / SIGTERM stop the worker at a frame boundary and quit with 130 / 143,
  // the parameters kept (a second signal ends the process at once). Headless runs keep the
  // default actions (nothing of the user's is at stake there).
  std::unique_ptr<monoscope::gui::StopSignals> stops;
  if (!headless) stops = std::make_unique<monoscope::gui::StopSignals>();
  monoscope::gui::MainWindow window(params, autosave, /*keepRecent=*/!headless);
  window.setHeadless(headless);
  if (stops)
    QObject::connect(stops.get(), &monoscope::gui::StopSignals::received, &window, [&](int s) {
      std::cerr << "monoscope: " << (s == SIGINT ? "SIGINT" : "SIGTERM")
                << ": stopping at the next frame boundary (again to stop at once)\n";
      const long k = window.stopForSignal();
      std::cerr << "monoscope: stopped, at frame " << k << " on screen; the parameters are kept in "
                << autosave.toStdString() << "\n";
      QApplication::exit(128 + s);
    });
  if (!opt.dataset.empty()) window.openPath(QString::fromStdString(opt.dataset));
  if (opt.demo) window.openDemo();
  if (!headless) {
    if (!QSettings().contains("window/geometry")) window.resize(1400, 900);  // else as left
    window.show();
    if (!keptWarning.isEmpty())
      QTimer::singleShot(0, &window, [&] { QMessageBox::warning(&window, "Monoscope", keptWarning); });
    const int status = app.exec();
    return stops->signal() ? 128 + stops->signal() : status;
  }

  window.resize(opt.width, opt.height);
  if (opt.offscreen) window.setAttribute(Qt::WA_DontShowOnScreen);
  window.show();
  QElapsedTimer t;
  t.start();
  // A window that is never mapped is never exposed: just let layout and GL set-up settle.
  if (!opt.offscreen)
    while (!(window.windowHandle() && window.windowHandle()->isExposed()) && t.elapsed() < 5000)
      QApplication::processEvents(QEventLoop::AllEvents, 50);
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
  QApplication::processEvents();
  if (!window.previewView()->isValid()) {
    std::cerr << "monoscope: the VTK view has no OpenGL context; run under xvfb-run\n";
    return 3;
  }
  if (!opt.dataset.empty() || opt.demo) {
    window.waitIdle();
    if (!window.dataset()) {
      std::cerr << "monoscope: cannot open the log: " << window.lastError().toStdString() << "\n";
      return 1;
    }
    if (opt.frame >= static_cast<long>(window.dataset()->size())) {
      std::cerr << "monoscope: --frame " << opt.frame << " is past the last frame ("
                << window.dataset()->size() - 1 << ")\n";
      return 2;
    }
    window.seek(opt.frame);
    window.waitIdle();
    if (!window.lastError().isEmpty()) {
      std::cerr << "monoscope: " << window.lastError().toStdString() << "\n";
      return 1;
    }
  }
  // --size is the window's size, or with --view the view's own.
  const bool oneView = opt.view != "window";
  const QImage img = window.grabView(QString::fromStdString(opt.view),
                                     oneView && opt.sizeGiven ? QSize(opt.width, opt.height) : QSize());
  if (img.isNull() || !img.save(QString::fromStdString(opt.screenshot), "PNG")) {
    std::cerr << "monoscope: cannot write screenshot '" << opt.screenshot << "'\n";
    return 1;
  }
  std::cerr << "monoscope: wrote " << opt.screenshot << " (" << img.width() << "x"
            << img.height() << ")\n";
  return 0;
}
