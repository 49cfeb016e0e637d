#include "monoscope_widgets/param_panel.h"

#include <cmath>

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QWheelEvent>
#include <QSpinBox>
#include <QVBoxLayout>

#include "monoscope/geometry.h"

namespace monoscope::widgets {

double displayFactor(const std::string& unit) {
  if (unit == "rad" || unit == "rad/m") return 180.0 / kPi;
  return 1.0;
}

QString displayUnit(const std::string& unit) {
  if (unit == "rad") return QString::fromUtf8("°");
  if (unit == "rad/m") return QString::fromUtf8("°/m");
  return QString::fromStdString(unit);
}

ParamPanel::ParamPanel(QWidget* parent) : QWidget(parent) { build(); }

void ParamPanel::build() {
  auto* outer = new QVBoxLayout(this);
  outer->setContentsMargins(0, 0, 0, 0);
  auto* top = new QHBoxLayout;
  auto* search = new QLineEdit(this);
  search->setObjectName("paramSearch");
  search->setPlaceholderText("Search parameters (name or help)");
  search->setClearButtonEnabled(true);
  connect(search, &QLineEdit::textChanged, this, [this](const QString& t) { setFilter(t); });
  top->addWidget(search, 1);
  auto* resetAllButton = new QPushButton("Reset all", this);
  resetAllButton->setObjectName("resetAll");
  resetAllButton->setToolTip("Every parameter back to its default (right-click a parameter or a "
                             "group to reset only it)");
  connect(resetAllButton, &QPushButton::clicked, this, [this] { resetAll(); });
  top->addWidget(resetAllButton);
  outer->addLayout(top);
  auto* scroll = new QScrollArea(this);
  scroll_ = scroll;
  scroll->setWidgetResizable(true);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  auto* body = new QWidget(scroll);
  auto* col = new QVBoxLayout(body);
  const auto& table = params_.table();
  std::size_t index = 0;
  for (const auto& module : table.modules()) {
    auto* box = new QGroupBox(QString::fromStdString(module.title), body);
    box->setObjectName(QString::fromStdString("group_" + module.group));
    box->setContextMenuPolicy(Qt::ActionsContextMenu);
    auto* resetBox = new QAction("Reset " + QString::fromStdString(module.title) + " to defaults", box);
    const std::string group = module.group;
    connect(resetBox, &QAction::triggered, this, [this, group] { resetGroup(group); });
    box->addAction(resetBox);
    groups_[module.group] = box;
    auto* form = new QFormLayout(box);
    form->setFieldGrowthPolicy(QFormLayout::AllNonFixedFieldsGrow);
    for (const auto& d : module.defs) {
      const std::size_t i = index++;
      QWidget* ed = nullptr;
      const QString tip = QString::fromStdString(d.help + "\n" + d.name + ": " + d.ruleText());
      switch (d.kind) {
        case ParamKind::Real: {
          auto* sb = new QDoubleSpinBox(box);
          const double f = displayFactor(d.unit);
          const double span = (d.max - d.min) * f;
          const int decimals = span <= 10 ? 4 : (span <= 1000 ? 3 : 2);
          sb->setDecimals(decimals);
          sb->setRange(d.min * f, d.max * f);
          sb->setSingleStep(span <= 10 ? 0.01 : 0.1);
          sb->setKeyboardTracking(false);  // commit on enter/focus-out/arrows, not per keystroke
          const QString u = displayUnit(d.unit);
          if (!u.isEmpty()) sb->setSuffix(" " + u);
          connect(sb, QOverload<double>::of(&QDoubleSpinBox::valueChanged), this,
                  [this, i, f](double v) { onEdited(i, v / f); });
          ed = sb;
          break;
        }
        case ParamKind::Integer: {
          auto* sb = new QSpinBox(box);
          sb->setRange(static_cast<int>(d.min), static_cast<int>(d.max));
          sb->setKeyboardTracking(false);
          if (!d.unit.empty()) sb->setSuffix(" " + QString::fromStdString(d.unit));
          connect(sb, QOverload<int>::of(&QSpinBox::valueChanged), this,
                  [this, i](int v) { onEdited(i, v); });
          ed = sb;
          break;
        }
        case ParamKind::Boolean: {
          auto* cb = new QCheckBox(box);
          connect(cb, &QCheckBox::toggled, this, [this, i](bool v) { onEdited(i, v ? 1 : 0); });
          ed = cb;
          break;
        }
        case ParamKind::Choice: {
          auto* cb = new QComboBox(box);
          for (const auto& c : d.choices) cb->addItem(QString::fromStdString(c));
          connect(cb, QOverload<int>::of(&QComboBox::currentIndexChanged), this,
                  [this, i](int v) { onEdited(i, v); });
          ed = cb;
          break;
        }
      }
      ed->setObjectName(QString::fromStdString(d.name));
      ed->setToolTip(tip);
      // The wheel changes a value only once the editor has the focus (click or Tab).
      ed->setFocusPolicy(Qt::StrongFocus);
      ed->installEventFilter(this);
      auto* label = new QLabel(QString::fromStdString(d.name), box);
      label->setToolTip(tip);
      auto* reset = new QAction(QString::fromStdString("Reset " + d.name + " to its default (" +
                                                       d.format(d.defaultValue) + ")"), box);
      connect(reset, &QAction::triggered, this, [this, i] {
        if (resetIndex(i)) emit paramsChanged(params_, QString::fromStdString(params_.table().defs()[i].name));
      });
      for (QWidget* w : {static_cast<QWidget*>(label), ed}) {
        w->setContextMenuPolicy(Qt::ActionsContextMenu);
        w->addAction(reset);
      }
      form->addRow(label, ed);
      editors_[i] = ed;
      labels_[i] = label;
    }
    col->addWidget(box);
  }
  col->addStretch(1);
  scroll->setWidget(body);
  outer->addWidget(scroll);
  for (std::size_t i = 0; i < table.defs().size(); ++i) refreshEditor(i);
}

void ParamPanel::refreshEditor(std::size_t i) {
  const auto& d = params_.table().defs()[i];
  QWidget* ed = editors_.at(i);
  const double v = params_.rawAt(i);
  const bool was = updating_;
  updating_ = true;
  if (auto* sb = qobject_cast<QDoubleSpinBox*>(ed)) sb->setValue(v * displayFactor(d.unit));
  else if (auto* si = qobject_cast<QSpinBox*>(ed)) si->setValue(static_cast<int>(v));
  else if (auto* cb = qobject_cast<QCheckBox*>(ed)) cb->setChecked(v != 0.0);
  else if (auto* co = qobject_cast<QComboBox*>(ed)) co->setCurrentIndex(static_cast<int>(v));
  updating_ = was;
}

void ParamPanel::setParams(const ParamSet& p) {
  params_ = p;
  for (std::size_t i = 0; i < params_.table().defs().size(); ++i) refreshEditor(i);
}

void ParamPanel::onEdited(std::size_t i, double stored) {
  if (updating_) return;
  const auto& d = params_.table().defs()[i];
  std::string why;
  // Spin boxes round to their decimals; keep the exact value when the display didn't change.
  if (d.kind == ParamKind::Real && std::fabs(params_.rawAt(i) - stored) * displayFactor(d.unit) <
                                        0.5 * std::pow(10.0, -static_cast<QDoubleSpinBox*>(editors_.at(i))->decimals()))
    return;
  if (!params_.set(d.name, stored, &why)) {
    refreshEditor(i);  // the editor's range makes this rare; never keep an invalid value
    return;
  }
  emit paramsChanged(params_, QString::fromStdString(d.name));
}

bool ParamPanel::setValue(const std::string& name, const std::string& text, std::string* why) {
  ParamSet next = params_;
  if (!next.setText(name, text, why)) return false;
  const int i = params_.table().indexOf(name);
  params_ = next;
  refreshEditor(static_cast<std::size_t>(i));
  emit paramsChanged(params_, QString::fromStdString(name));
  return true;
}

bool ParamPanel::eventFilter(QObject* o, QEvent* e) {
  if (e->type() == QEvent::Wheel) {
    auto* w = qobject_cast<QWidget*>(o);
    if (w && !w->hasFocus()) {
      // Scroll the panel instead of changing the value.
      QApplication::sendEvent(scroll_->verticalScrollBar(), e);
      return true;
    }
  }
  return QWidget::eventFilter(o, e);
}

int ParamPanel::setFilter(const QString& text) {
  const QString t = text.trimmed();
  const auto& defs = params_.table().defs();
  std::map<std::string, bool> groupShown;
  int shown = 0;
  for (std::size_t i = 0; i < defs.size(); ++i) {
    const auto& d = defs[i];
    const bool on = t.isEmpty() || QString::fromStdString(d.name).contains(t, Qt::CaseInsensitive) ||
                    QString::fromStdString(d.help).contains(t, Qt::CaseInsensitive);
    labels_.at(i)->setVisible(on);
    editors_.at(i)->setVisible(on);
    groupShown[d.group] = groupShown[d.group] || on;
    shown += on;
  }
  for (auto& [g, box] : groups_) box->setVisible(groupShown[g]);
  return shown;
}

bool ParamPanel::isShown(const std::string& name) const {
  const int i = params_.table().indexOf(name);
  return i >= 0 && !editors_.at(static_cast<std::size_t>(i))->isHidden();
}

bool ParamPanel::resetIndex(std::size_t i) {
  const auto& d = params_.table().defs()[i];
  if (params_.rawAt(i) == d.defaultValue) return false;
  std::string why;
  if (!params_.set(d.name, d.defaultValue, &why)) return false;
  refreshEditor(i);
  return true;
}

int ParamPanel::resetToDefault(const std::string& name) {
  const int i = params_.table().indexOf(name);
  if (i < 0 || !resetIndex(static_cast<std::size_t>(i))) return 0;
  emit paramsChanged(params_, QString::fromStdString(name));
  return 1;
}

int ParamPanel::resetGroup(const std::string& group) {
  const auto& defs = params_.table().defs();
  int n = 0;
  for (std::size_t i = 0; i < defs.size(); ++i)
    if ((group.empty() || defs[i].group == group) && resetIndex(i)) {
      ++n;
      emit paramsChanged(params_, QString::fromStdString(defs[i].name));
    }
  return n;
}

int ParamPanel::resetAll() { return resetGroup(""); }

QWidget* ParamPanel::editor(const std::string& name) const {
  const int i = params_.table().indexOf(name);
  return i < 0 ? nullptr : editors_.at(static_cast<std::size_t>(i));
}

}  // namespace monoscope::widgets
