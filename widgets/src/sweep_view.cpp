#include "monoscope_widgets/sweep_view.h"

#include <QDir>
#include <functional>
#include <limits>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>

#include "monoscope/error.h"
#include "monoscope/sweep.h"

namespace monoscope::widgets {
namespace {

std::vector<QStringList> toRows(const SweepTable& t) {
  std::vector<QStringList> out;
  for (const auto& r : t.rows) {
    QStringList l;
    for (const auto& c : r) l << QString::fromStdString(c);
    out.push_back(l);
  }
  return out;
}

QStringList toList(const std::vector<std::string>& v) {
  QStringList l;
  for (const auto& s : v) l << QString::fromStdString(s);
  return l;
}

// A cell that sorts as a number when it is one ("nan" sorts below every number).
QTableWidgetItem* cell(const QString& text) {
  auto* it = new QTableWidgetItem;
  bool ok = false;
  const double v = text.toDouble(&ok);
  if (ok) it->setData(Qt::EditRole, v);
  else if (text == "nan") it->setData(Qt::EditRole, -std::numeric_limits<double>::infinity()), it->setText("nan");
  else it->setText(text);
  it->setFlags(it->flags() & ~Qt::ItemIsEditable);
  return it;
}

void fill(QTableWidget* t, const QStringList& header, const std::vector<QStringList>& rows,
          const std::function<bool(const QStringList&)>& keep) {
  t->setSortingEnabled(false);
  t->clear();
  t->setColumnCount(header.size());
  t->setHorizontalHeaderLabels(header);
  int n = 0;
  for (const auto& r : rows) n += keep(r) ? 1 : 0;
  t->setRowCount(n);
  int i = 0;
  for (const auto& r : rows) {
    if (!keep(r)) continue;
    for (int c = 0; c < r.size() && c < header.size(); ++c) t->setItem(i, c, cell(r[c]));
    ++i;
  }
  t->setSortingEnabled(true);
  t->resizeColumnsToContents();
}

}  // namespace

bool loadSweepViewModel(const QString& dir, SweepViewModel* out, QString* why) {
  try {
    const SweepTable s = readCsv(QDir(dir).filePath("summary.csv").toStdString());
    const SweepTable r = readCsv(QDir(dir).filePath("runs.csv").toStdString());
    out->folder = dir;
    out->summary_header = toList(s.header);
    out->summary = toRows(s);
    out->runs_header = toList(r.header);
    out->runs = toRows(r);
    return true;
  } catch (const Error& e) {
    if (why) *why = QString::fromStdString(e.what()) +
                    " (a sweep folder after 'monoscope-cli sweep' or 'sweep-report')";
    return false;
  }
}

SweepView::SweepView(QWidget* parent) : QWidget(parent) {
  auto* lay = new QVBoxLayout(this);
  title_ = new QLabel("No sweep open", this);
  lay->addWidget(title_);
  auto* split = new QSplitter(Qt::Vertical, this);
  summary_ = new QTableWidget(split);
  runs_ = new QTableWidget(split);
  for (auto* t : {summary_, runs_}) {
    t->setSelectionBehavior(QAbstractItemView::SelectRows);
    t->setSelectionMode(QAbstractItemView::SingleSelection);
    t->setEditTriggers(QAbstractItemView::NoEditTriggers);
  }
  lay->addWidget(split, 1);
  auto* buttons = new QHBoxLayout;
  auto* all = new QPushButton("All runs", this);
  open_ = new QPushButton("Open run", this);
  open_->setToolTip("Open the selected run's log with that run's parameters");
  buttons->addWidget(all);
  buttons->addStretch(1);
  buttons->addWidget(open_);
  lay->addLayout(buttons);
  connect(summary_, &QTableWidget::itemSelectionChanged, this, [this] {
    const int r = summary_->currentRow();
    if (r >= 0 && summary_->item(r, 0)) showRuns(summary_->item(r, 0)->text());
  });
  connect(all, &QPushButton::clicked, this, [this] { showRuns(QString()); });
  connect(runs_, &QTableWidget::cellDoubleClicked, this, [this] { openCurrentRun(); });
  connect(open_, &QPushButton::clicked, this, [this] { openCurrentRun(); });
}

bool SweepView::openFolder(const QString& dir, QString* why) {
  SweepViewModel m;
  if (!loadSweepViewModel(dir, &m, why)) return false;
  setModel(std::move(m));
  return true;
}

void SweepView::setModel(SweepViewModel m) {
  model_ = std::move(m);
  title_->setText(QString("%1: %2 configurations, %3 runs").arg(model_.folder).arg(model_.summary.size()).arg(model_.runs.size()));
  fill(summary_, model_.summary_header, model_.summary, [](const QStringList&) { return true; });
  showRuns(QString());
}

void SweepView::showRuns(const QString& config) {
  const int c = static_cast<int>(model_.runs_header.indexOf("config"));
  fill(runs_, model_.runs_header, model_.runs,
       [&](const QStringList& r) { return config.isEmpty() || (c >= 0 && c < r.size() && r[c] == config); });
}

QString SweepView::currentRun() const {
  const int r = runs_->currentRow();
  const int c = static_cast<int>(model_.runs_header.indexOf("run"));
  if (r < 0 || c < 0 || !runs_->item(r, c)) return {};
  return runs_->item(r, c)->text();
}

bool SweepView::runInputs(const QString& runId, QString* log, QString* params, QString* why) const {
  const QDir run(QDir(model_.folder).filePath("runs/" + runId));
  try {
    const SweepResult res = readSweepResult(run.filePath("result.json").toStdString());
    for (std::size_t i = 0; i + 1 < res.command.size(); ++i)
      if (res.command[i] == "--dataset") {
        *log = QString::fromStdString(res.command[i + 1]);
        *params = run.filePath("params.json");
        return true;
      }
    if (why) *why = runId + ": the run has no log folder to open (its inputs are its arguments)";
  } catch (const Error& e) {
    if (why) *why = QString::fromStdString(e.what());
  }
  return false;
}

void SweepView::openCurrentRun() {
  const QString id = currentRun();
  if (id.isEmpty()) return;
  QString log, params, why;
  if (runInputs(id, &log, &params, &why)) emit openRunRequested(log, params);
  else QMessageBox::information(this, "Sweep", why);
}

}  // namespace monoscope::widgets
