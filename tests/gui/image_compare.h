// Screenshot comparison with a tolerance, and baselines that can be regenerated.
#pragma once

#include <QImage>
#include <QString>

namespace monoscope::test {

struct ImageDiff {
  bool sizeMatches = false;
  double fractionDifferent = 1.0;  // pixels whose largest channel difference exceeds `level`
  int maxChannelDiff = 255;
  QImage diff;                     // red where different
};

// `level`: per-channel difference (0..255) below which a pixel counts as equal; absorbs
// anti-aliasing noise.
ImageDiff compareImages(const QImage& actual, const QImage& expected, int level = 40);

// Compares `actual` with baselines/NAME.png. Passes when at most `maxFraction` of the pixels
// differ. With MONOSCOPE_UPDATE_BASELINES=1 in the environment, writes the baseline instead.
// On failure writes NAME.actual.png and NAME.diff.png beside the baseline (CI artefacts) and
// fills `message`.
bool matchesBaseline(const QImage& actual, const QString& name, double maxFraction,
                     QString* message);

}  // namespace monoscope::test
