// The sweep view on a sweep folder made in the test (results written through core's sweep.h,
// merged like `monoscope-cli sweep` does): the summary, sorting by any column as numbers, the
// runs of the chosen configuration, and opening a run's log with its parameters.
#include <filesystem>
#include <fstream>

#include <QApplication>
#include <QHeaderView>
#include <QSignalSpy>
#include <QTableWidget>
#include <gtest/gtest.h>

#include "monoscope/sweep.h"
#include "monoscope_widgets/sweep_view.h"
#include "test_support.h"

using namespace monoscope;
using namespace monoscope::widgets;
namespace fs = std::filesystem;

namespace {

// Two configurations (slam_particles 100 | 300) x 3 seeds; run r0004 failed.
std::string makeSweepFolder() {
  const std::string dir = test::tempDir("gui_sweep");
  const std::string spec = std::string(R"({"format": "monoscope-sweep", "version": 1, "subcommand": "slam",)") +
                           R"("datasets": [{"name": "loop", "path": "/data/loop"}], "seeds": [1, 2, 3],)" +
                           R"("grid": {"slam_particles": [100, 300]}, "goals": [{"figure": "ate_best_m", "max": 0.05}]})";
  const SweepSpec s = parseSweepSpec(spec, "gui.sweep.json", dir);
  const auto runs = expandSweep(s);
  for (const auto& r : runs) {
    SweepResult res;
    res.index = r.index;
    res.id = r.id;
    res.config_id = r.config_id;
    res.dataset = "loop";
    res.seed = r.seed;
    res.grid = r.grid;
    res.command = sweepRunArgv(s, r, "", dir + "/runs/" + r.id + "/out");
    res.params_json = R"({"format": "monoscope-params", "version": 1, "params": {}})";
    if (r.index == 4) {
      res.exit_status = 1;
      res.error = "simulated failure";
    } else {
      // Configuration c01 is better: 0.02.. against 0.06..
      res.figures["ate_best_m"] = (r.config == 0 ? 0.06 : 0.02) + 0.001 * double(r.seed);
    }
    fs::create_directories(dir + "/runs/" + r.id);
    writeSweepResult(dir + "/runs/" + r.id + "/result.json", res);
    std::ofstream(dir + "/runs/" + r.id + "/params.json") << res.params_json;
  }
  writeSweepTables(mergeSweep(s, runs, dir), dir);
  return dir;
}

int column(QTableWidget* t, const QString& name) {
  for (int c = 0; c < t->columnCount(); ++c)
    if (t->horizontalHeaderItem(c)->text() == name) return c;
  return -1;
}

}  // namespace

TEST(GuiSweep, ShowsTheSummarySortsAndOpensARun) {
  const std::string dir = makeSweepFolder();
  SweepView v;
  v.resize(900, 600);
  v.setAttribute(Qt::WA_DontShowOnScreen);
  v.show();
  QString why;
  ASSERT_TRUE(v.openFolder(QString::fromStdString(dir), &why)) << why.toStdString();
  QTableWidget* s = v.summaryTable();
  ASSERT_EQ(s->rowCount(), 2);
  const int med = column(s, "ate_best_m_median");
  const int goal = column(s, "goal ate_best_m<=0.05");
  ASSERT_GE(med, 0);
  ASSERT_GE(goal, 0);
  EXPECT_EQ(s->item(0, 0)->text(), "c00");
  EXPECT_EQ(s->item(1, goal)->text(), "2");  // c01's two ok seeds meet it, the failed one not
  // Sorting by the median puts c01 (0.02...) first; descending puts it last.
  s->sortItems(med, Qt::AscendingOrder);
  EXPECT_EQ(s->item(0, 0)->text(), "c01");
  s->sortItems(med, Qt::DescendingOrder);
  EXPECT_EQ(s->item(0, 0)->text(), "c00");
  // Choosing a configuration lists its runs.
  EXPECT_EQ(v.runsTable()->rowCount(), 6);
  s->selectRow(1);  // c01 after the descending sort
  QApplication::processEvents();
  ASSERT_EQ(v.runsTable()->rowCount(), 3);
  QTableWidget* r = v.runsTable();
  const int status = column(r, "status"), err = column(r, "error");
  int failedRow = -1;
  for (int i = 0; i < r->rowCount(); ++i)
    if (r->item(i, status)->text() == "failed") failedRow = i;
  ASSERT_GE(failedRow, 0);
  EXPECT_EQ(r->item(failedRow, err)->text(), "simulated failure");
  // Sorting the runs by seed, then opening the first one: its log and its params.json.
  r->sortItems(column(r, "seed"), Qt::DescendingOrder);
  r->selectRow(0);
  EXPECT_EQ(v.currentRun(), "r0005");
  QSignalSpy spy(&v, &SweepView::openRunRequested);
  emit r->cellDoubleClicked(0, 0);
  ASSERT_EQ(spy.count(), 1);
  EXPECT_EQ(spy.at(0).at(0).toString(), "/data/loop");
  EXPECT_EQ(spy.at(0).at(1).toString(), QString::fromStdString(dir + "/runs/r0005/params.json"));
}

TEST(GuiSweep, AFolderWithoutTablesIsRefusedWithTheReason) {
  SweepView v;
  QString why;
  EXPECT_FALSE(v.openFolder(QString::fromStdString(test::tempDir("gui_sweep_empty")), &why));
  EXPECT_TRUE(why.contains("summary.csv")) << why.toStdString();
  EXPECT_EQ(v.summaryTable()->rowCount(), 0);
}
