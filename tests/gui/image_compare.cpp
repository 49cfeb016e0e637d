#include "image_compare.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include <QDir>
#include <QFileInfo>

namespace monoscope::test {

ImageDiff compareImages(const QImage& actualIn, const QImage& expectedIn, int level) {
  ImageDiff d;
  const QImage a = actualIn.convertToFormat(QImage::Format_RGB32);
  const QImage e = expectedIn.convertToFormat(QImage::Format_RGB32);
  d.sizeMatches = a.size() == e.size();
  if (!d.sizeMatches || a.isNull()) return d;
  d.diff = QImage(a.size(), QImage::Format_RGB32);
  long long different = 0;
  int maxd = 0;
  for (int y = 0; y < a.height(); ++y) {
    const QRgb* pa = reinterpret_cast<const QRgb*>(a.constScanLine(y));
    const QRgb* pe = reinterpret_cast<const QRgb*>(e.constScanLine(y));
    QRgb* pd = reinterpret_cast<QRgb*>(d.diff.scanLine(y));
    for (int x = 0; x < a.width(); ++x) {
      const int m = std::max({std::abs(qRed(pa[x]) - qRed(pe[x])),
                              std::abs(qGreen(pa[x]) - qGreen(pe[x])),
                              std::abs(qBlue(pa[x]) - qBlue(pe[x]))});
      maxd = std::max(maxd, m);
      if (m > level) {
        ++different;
        pd[x] = qRgb(255, 0, 0);
      } else {
        const int g = 200 + qGray(pe[x]) / 5;
        pd[x] = qRgb(g, g, g);
      }
    }
  }
  d.maxChannelDiff = maxd;
  d.fractionDifferent = double(different) / double(a.width() * a.height());
  return d;
}

bool matchesBaseline(const QImage& actual, const QString& name, double maxFraction,
                     QString* message) {
  const QString dir = MONOSCOPE_BASELINE_DIR;
  const QString path = dir + "/" + name + ".png";
  const char* update = std::getenv("MONOSCOPE_UPDATE_BASELINES");
  if (update && std::strcmp(update, "1") == 0) {
    QDir().mkpath(dir);
    actual.save(path, "PNG");
    if (message) *message = "baseline written: " + path;
    return true;
  }
  QImage expected;
  if (!expected.load(path)) {
    if (message)
      *message = "no baseline " + path + " (run with MONOSCOPE_UPDATE_BASELINES=1 to create it)";
    actual.save(dir + "/" + name + ".actual.png", "PNG");
    return false;
  }
  const ImageDiff d = compareImages(actual, expected);
  const bool ok = d.sizeMatches && d.fractionDifferent <= maxFraction;
  if (!ok) {
    actual.save(dir + "/" + name + ".actual.png", "PNG");
    if (!d.diff.isNull()) d.diff.save(dir + "/" + name + ".diff.png", "PNG");
    if (message)
      *message = QString("%1 differs from its baseline: size %2, %3% of pixels differ (max %4%), "
                         "max channel diff %5; see %6.actual.png and .diff.png")
                     .arg(name)
                     .arg(d.sizeMatches ? "equal" : "DIFFERENT")
                     .arg(100.0 * d.fractionDifferent, 0, 'f', 3)
                     .arg(100.0 * maxFraction, 0, 'f', 3)
                     .arg(d.maxChannelDiff)
                     .arg(dir + "/" + name);
  }
  return ok;
}

}  // namespace monoscope::test
