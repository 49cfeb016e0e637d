// The sweep view: a sweep folder's summary (one row per configuration: median, 10th/90th
// percentile, min, max, goals met) above its runs (one row per run: seed, status, error,
// figures), both sortable by any column (numbers sort as numbers). Selecting a configuration
// lists its runs; double-clicking a run (or "Open run") emits openRunRequested with the run's
// log and its params.json, which the main window opens. Reads what `monoscope-cli sweep`
// wrote (summary.csv, runs.csv, runs/<id>/result.json; docs/sweeps.md); never runs anything.
//
//   auto* v = new SweepView;
//   QString why;
//   if (!v->openFolder("/tmp/sweep", &why)) ...;   // or v->setModel(loadSweepViewModel(dir))
#pragma once

#include <QString>
#include <QStringList>
#include <QWidget>
#include <vector>

class QLabel;
class QPushButton;
class QTableWidget;

namespace monoscope::widgets {

struct SweepViewModel {
  QString folder;
  QStringList summary_header;
  std::vector<QStringList> summary;  // rows of summary.csv
  QStringList runs_header;
  std::vector<QStringList> runs;     // rows of runs.csv
};

// Reads DIR/summary.csv and DIR/runs.csv; false with why when the folder is not a merged sweep.
bool loadSweepViewModel(const QString& dir, SweepViewModel* out, QString* why);

class SweepView : public QWidget {
  Q_OBJECT
 public:
  explicit SweepView(QWidget* parent = nullptr);
  bool openFolder(const QString& dir, QString* why);
  void setModel(SweepViewModel m);
  const SweepViewModel& model() const { return model_; }
  QTableWidget* summaryTable() const { return summary_; }
  QTableWidget* runsTable() const { return runs_; }
  // The log and parameter file of a run ("r0003"); false with why when it has no log to open
  // (e.g. a match run, whose inputs are two images).
  bool runInputs(const QString& runId, QString* log, QString* params, QString* why) const;
  // The run of the runs table's current row, or "".
  QString currentRun() const;

 signals:
  void openRunRequested(const QString& log, const QString& params);

 private:
  void showRuns(const QString& config);
  void openCurrentRun();
  SweepViewModel model_;
  QLabel* title_;
  QTableWidget* summary_;
  QTableWidget* runs_;
  QPushButton* open_;
};

}  // namespace monoscope::widgets
