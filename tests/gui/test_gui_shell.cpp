// The GUI shell: the motion-preview view against a committed baseline, the live update through
// the parameter panel (coalesced), parameter files, and the headless command line.
#include <QApplication>
#include <QDoubleSpinBox>
#include <QFile>
#include <QImage>
#include <QTest>
#include <gtest/gtest.h>

#include "image_compare.h"
#include "main_window.h"
#include "monoscope/preview.h"
#include "monoscope_widgets/motion_preview_view.h"
#include "monoscope_widgets/param_panel.h"
#include "test_support.h"

using monoscope::ParamSet;
using monoscope::gui::MainWindow;

namespace {

constexpr int kW = 1100, kH = 720;
// With style, font, palette, size and seed pinned the grabs are deterministic; up to 0.02 % of
// the pixels may still differ (GL rasterisation on another Mesa). A changed cloud (other
// alpha, other seed, other model) moves far more (ScreenshotFailsWhenTheCloudChanges).
constexpr double kTolerance = 0.0002;

ParamSet fixedParams() {
  ParamSet p;
  p.setOrThrow("alpha_for", 0.15);
  p.setOrThrow("alpha_side", 0.3);
  p.setOrThrow("alpha_rot", 0.1);
  p.setOrThrow("alpha_rot_for", 0.05);
  p.setOrThrow("preview_side", 0.4);
  p.setOrThrow("preview_samples", 400.0);
  return p;
}

std::unique_ptr<MainWindow> shownWindow(const ParamSet& p) {
  auto w = std::make_unique<MainWindow>(p);
  w->resize(kW, kH);
  w->setAttribute(Qt::WA_DontShowOnScreen);
  w->show();
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
  EXPECT_TRUE(w->previewView()->isValid()) << "no OpenGL context; run under xvfb-run";
  return w;
}

}  // namespace

TEST(GuiShell, WindowWithPreviewCloudMatchesBaseline) {
  auto w = shownWindow(fixedParams());
  const QImage img = w->grabView();
  ASSERT_EQ(img.size(), QSize(kW, kH));
  QString msg;
  EXPECT_TRUE(monoscope::test::matchesBaseline(img, "main_window_preview", kTolerance, &msg))
      << msg.toStdString();
}

TEST(GuiShell, PreviewViewMatchesBaseline) {
  auto w = shownWindow(fixedParams());
  const QImage img = w->previewView()->grabView();
  QString msg;
  EXPECT_TRUE(monoscope::test::matchesBaseline(img, "motion_preview_view", kTolerance, &msg))
      << msg.toStdString();
}

TEST(GuiShell, ScreenshotFailsWhenTheCloudChanges) {
  // The comparison must catch a changed cloud: a different alpha, and a different seed.
  for (const char* change : {"alpha_for=0.2", "seed=43", "motion_model=rfr"}) {
    ParamSet p = fixedParams();
    std::string why;
    ASSERT_TRUE(p.applyOverride(change, &why)) << why;
    auto w = shownWindow(p);
    const QImage img = w->grabView();
    QImage baseline(QString(MONOSCOPE_BASELINE_DIR) + "/main_window_preview.png");
    ASSERT_FALSE(baseline.isNull());
    const auto d = monoscope::test::compareImages(img, baseline);
    EXPECT_GT(d.fractionDifferent, 5 * kTolerance) << change;
    QString msg;
    EXPECT_FALSE(monoscope::test::matchesBaseline(img, "main_window_preview", kTolerance, &msg))
        << change;
  }
}

TEST(GuiShell, VtkViewIsNotBlack) {
  auto w = shownWindow(fixedParams());
  const QImage img = w->previewView()->grabView().convertToFormat(QImage::Format_RGB32);
  long dark = 0, light = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const int g = qGray(img.pixel(x, y));
      dark += g < 100;
      light += g > 200;
    }
  EXPECT_GT(light, img.width() * img.height() / 2) << "background missing (black grab?)";
  EXPECT_GT(dark, 200) << "no cloud drawn";
}

TEST(GuiShell, AlphaChangeInPanelUpdatesPreviewCoalesced) {
  auto w = shownWindow(fixedParams());
  w->grabView();
  const auto before = w->previewView()->preview().samples;
  const int rendersBefore = w->previewView()->renderCount();
  auto* sb = qobject_cast<QDoubleSpinBox*>(w->paramPanel()->editor("alpha_for"));
  ASSERT_NE(sb, nullptr);
  // Five quick edits, as a user dragging the value: one resample, one render.
  for (double v : {0.16, 0.17, 0.18, 0.19, 0.3}) sb->setValue(v);
  EXPECT_EQ(w->params().real("alpha_for"), 0.3);
  // However loaded the machine: wait for the one render (at most 10 s), then a little more.
  for (int i = 0; i < 500 && w->previewView()->renderCount() == rendersBefore; ++i) QTest::qWait(20);
  QTest::qWait(200);
  const auto after = w->previewView()->preview().samples;
  ASSERT_EQ(before.size(), after.size());
  EXPECT_NE(before[0], after[0]);
  // The forward spread follows the new alpha: the step is 1 m forward, so sigma = 0.3 m.
  double m = 0, m2 = 0;
  for (const auto& p : after) {
    m += p.y;
    m2 += p.y * p.y;
  }
  m /= after.size();
  const double sd = std::sqrt(m2 / after.size() - m * m);
  EXPECT_NEAR(sd, 0.3, 0.05);
  EXPECT_EQ(w->previewView()->renderCount(), rendersBefore + 1);
}

TEST(GuiShell, AngleParametersShownInDegrees) {
  auto w = shownWindow(fixedParams());
  auto* sb = qobject_cast<QDoubleSpinBox*>(w->paramPanel()->editor("preview_rot"));
  ASSERT_NE(sb, nullptr);
  EXPECT_NEAR(sb->value(), 0.5 * 180 / M_PI, 1e-3);
  sb->setValue(45.0);
  EXPECT_NEAR(w->params().real("preview_rot"), M_PI / 4, 1e-9);
}

TEST(GuiShell, SaveAndLoadParameters) {
  const std::string dir = monoscope::test::tempDir("gui");
  auto w = shownWindow(fixedParams());
  std::string why;
  ASSERT_TRUE(w->paramPanel()->setValue("alpha_side", "0.33", &why)) << why;
  QString err;
  ASSERT_TRUE(w->saveParams(QString::fromStdString(dir + "/p.json"), &err)) << err.toStdString();
  auto w2 = shownWindow(ParamSet());
  ASSERT_TRUE(w2->loadParams(QString::fromStdString(dir + "/p.json"), &err)) << err.toStdString();
  EXPECT_EQ(w2->params(), w->params());
  // A bad file is refused with a message naming it, and nothing is lost.
  QFile f(QString::fromStdString(dir + "/bad.json"));
  ASSERT_TRUE(f.open(QIODevice::WriteOnly));
  f.write(R"({"format":"monoscope-params","version":1,"params":{"alpha_for":-3}})");
  f.close();
  const ParamSet keep = w2->params();
  EXPECT_FALSE(w2->loadParams(f.fileName(), &err));
  EXPECT_TRUE(err.contains("bad.json")) << err.toStdString();
  EXPECT_TRUE(err.contains("alpha_for")) << err.toStdString();
  EXPECT_EQ(w2->params(), keep);
}

TEST(GuiHeadless, ScreenshotCommandWritesPngOfRequestedSize) {
  const std::string dir = monoscope::test::tempDir("gui");
  const auto r = monoscope::test::runCommand(std::string(MONOSCOPE_GUI_PATH) +
                                             " --offscreen --screenshot " + dir +
                                             "/w.png --size 800x600 --set alpha_for=0.1");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  QImage img(QString::fromStdString(dir + "/w.png"));
  EXPECT_EQ(img.size(), QSize(800, 600));
}

TEST(GuiHeadless, ScreenshotCommandMatchesInProcessWindow) {
  // The command line and the in-process window render the same pixels for the same params.
  const std::string dir = monoscope::test::tempDir("gui");
  const auto r = monoscope::test::runCommand(
      std::string(MONOSCOPE_GUI_PATH) + " --offscreen --screenshot " + dir + "/w.png --size " +
      std::to_string(kW) + "x" + std::to_string(kH) +
      " --set alpha_for=0.15 --set alpha_side=0.3 --set alpha_rot=0.1 --set alpha_rot_for=0.05"
      " --set preview_side=0.4 --set preview_samples=400");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  QImage img(QString::fromStdString(dir + "/w.png"));
  QString msg;
  EXPECT_TRUE(monoscope::test::matchesBaseline(img, "main_window_preview", kTolerance, &msg))
      << msg.toStdString();
}

TEST(GuiHeadless, BadArgumentsExitTwoWithMessage) {
  const std::string gui = MONOSCOPE_GUI_PATH;
  auto r = monoscope::test::runCommand(gui + " --offscreen --screenshot /tmp/x.png --set alpha_for=-1");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("alpha_for"), std::string::npos) << r.err;
  r = monoscope::test::runCommand(gui + " --offscreen --screenshot /tmp/x.png --size 12");
  EXPECT_EQ(r.exitCode, 2);
  r = monoscope::test::runCommand(gui + " --bogus");
  EXPECT_EQ(r.exitCode, 2);
  r = monoscope::test::runCommand(gui + " --help");
  EXPECT_EQ(r.exitCode, 0);
}

TEST(GuiHeadless, NoXServerGivesClearErrorNotCrash) {
  const std::string dir = monoscope::test::tempDir("gui");
  const auto r = monoscope::test::runCommand("env -u DISPLAY -u WAYLAND_DISPLAY " +
                                             std::string(MONOSCOPE_GUI_PATH) +
                                             " --offscreen --screenshot " + dir + "/w.png");
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_NE(r.err.find("OpenGL"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("xvfb-run"), std::string::npos) << r.err;
}
