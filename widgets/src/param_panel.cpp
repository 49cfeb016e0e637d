#include "monoscope_widgets/param_panel.h"

#include <cmath>

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QLabel>
#include <QScrollArea>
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
  auto* scroll = new QScrollArea(this);
  scroll->setWidgetResizable(true);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  auto* body = new QWidget(scroll);
  auto* col = new QVBoxLayout(body);
  const auto& table = params_.table();
  std::size_t index = 0;
  for (const auto& module : table.modules()) {
    auto* box = new QGroupBox(QString::fromStdString(module.title), body);
    box->setObjectName(QString::fromStdString("group_" + module.group));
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
      auto* label = new QLabel(QString::fromStdString(d.name), box);
      label->setToolTip(tip);
      form->addRow(label, ed);
      editors_[i] = ed;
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

QWidget* ParamPanel::editor(const std::string& name) const {
  const int i = params_.table().indexOf(name);
  return i < 0 ? nullptr : editors_.at(static_cast<std::size_t>(i));
}

}  // namespace monoscope::widgets
