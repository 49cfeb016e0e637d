// monoscope: the GUI. `monoscope --help` lists the options; `--offscreen --screenshot FILE`
// renders the window headless (under Xvfb) and exits.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <QApplication>
#include <QDateTime>
#include <QFile>
#include <QMessageBox>
#include <QTimer>
#include <QDir>
#include <QElapsedTimer>
#include <QStandardPaths>
#include <QWindow>

#include "app_setup.h"
#include "main_window.h"
#include "monoscope/error.h"
#include "monoscope/params.h"
#include "monoscope_widgets/motion_preview_view.h"

namespace {

const char* kUsage =
    "usage: monoscope [--dataset PATH | --demo] [--params FILE] [--set NAME=VALUE ...]\n"
    "       monoscope --offscreen --screenshot OUT.png [--dataset PATH | --demo] [--frame N]\n"
    "                 [--view window|image|assignment|particles|landmark-histogram|map|\n"
    "                         correction|islands|preview]\n"
    "                 [--size WxH] [--params FILE] [--set NAME=VALUE ...]\n"
    "\n"
    "options:\n"
    "  --dataset PATH       open a log: a native log folder, an MRCLAM folder (PATH#robotN\n"
    "                       picks the robot), a TUM RGB-D folder or a CARMEN log file\n"
    "  --demo               open the simulator's demo log (generated once into the cache)\n"
    "  --frame N            with --screenshot: run to frame N first (default 0)\n"
    "  --view NAME          with --screenshot: grab one view instead of the window\n"
    "  --params FILE        load a JSON parameter file (docs/parameters.md)\n"
    "  --set NAME=VALUE     override one parameter (repeatable; after --params)\n"
    "  --offscreen          render without showing a window (Qt's offscreen platform; the\n"
    "                       VTK views still need an X server: run under xvfb-run)\n"
    "  --screenshot FILE    write a PNG of the window and exit (0 on success)\n"
    "  --size WxH           window size for --screenshot (default 1200x800)\n"
    "  --help               show this help\n"
    "\n"
    "exit status: 0 ok, 1 error, 2 usage error, 3 no OpenGL context\n";

struct Options {
  bool offscreen = false;
  std::string screenshot;
  int width = 1200, height = 800;
  std::string paramsFile;
  std::vector<std::string> sets;
  std::string dataset;
  bool demo = false;
  long frame = 0;
  std::string view = "window";
};

[[noreturn]] void usageError(const std::string& msg) {
  std::cerr << "monoscope: " << msg << "\n" << kUsage;
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  auto need = [&](int& i) -> std::string {
    if (i + 1 >= argc) usageError(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (a == "--offscreen") {
      o.offscreen = true;
    } else if (a == "--screenshot") {
      o.screenshot = need(i);
    } else if (a == "--size") {
      const std::string s = need(i);
      int w = 0, h = 0;
      char x = 0, extra = 0;
      if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 64 ||
          h < 64 || w > 8192 || h > 8192)
        usageError("--size must be WxH with 64 <= W, H <= 8192, got '" + s + "'");
      o.width = w;
      o.height = h;
    } else if (a == "--dataset") {
      o.dataset = need(i);
    } else if (a == "--demo") {
      o.demo = true;
    } else if (a == "--frame") {
      const std::string f = need(i);
      char* end = nullptr;
      o.frame = std::strtol(f.c_str(), &end, 10);
      if (f.empty() || *end != '\0' || o.frame < 0) usageError("--frame must be a frame index >= 0, got '" + f + "'");
    } else if (a == "--view") {
      o.view = need(i);
      const auto names = monoscope::gui::MainWindow::viewNames();
      if (!names.contains(QString::fromStdString(o.view)))
        usageError("--view must be one of " + names.join("|").toStdString() + ", got '" + o.view + "'");
    } else if (a == "--params") {
      o.paramsFile = need(i);
    } else if (a == "--set") {
      o.sets.push_back(need(i));
    } else if (a.rfind("--set=", 0) == 0) {
      o.sets.push_back(a.substr(6));
    } else {
      usageError("unknown argument '" + a + "'");
    }
  }
  if (!o.dataset.empty() && o.demo) usageError("give --dataset PATH or --demo, not both");
  if (o.offscreen && o.screenshot.empty())
    usageError("--offscreen needs --screenshot FILE (there is no window to interact with)");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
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
    if (!params.applyOverride(s, &why)) usageError("--set " + s + ": " + why);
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

  monoscope::gui::MainWindow window(params, autosave, /*keepRecent=*/!headless);
  window.setHeadless(headless);
  if (!opt.dataset.empty()) window.openPath(QString::fromStdString(opt.dataset));
  if (opt.demo) window.openDemo();
  if (!headless) {
    window.resize(1400, 900);
    window.show();
    if (!keptWarning.isEmpty())
      QTimer::singleShot(0, &window, [&] { QMessageBox::warning(&window, "Monoscope", keptWarning); });
    return app.exec();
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
  const QImage img = window.grabView(QString::fromStdString(opt.view));
  if (img.isNull() || !img.save(QString::fromStdString(opt.screenshot), "PNG")) {
    std::cerr << "monoscope: cannot write screenshot '" << opt.screenshot << "'\n";
    return 1;
  }
  std::cerr << "monoscope: wrote " << opt.screenshot << " (" << img.width() << "x"
            << img.height() << ")\n";
  return 0;
}
