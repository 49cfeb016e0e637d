// The parameter panel, generated from core's parameter table (ParamTable::global()): one group
// per module, one editor per parameter with its range, unit and help (tooltip). Angles are
// shown in degrees ("rad" and "rad/m" units); values are stored in radians.
// A search box above filters the parameters by name or help text; each parameter's and each
// group's context menu resets it to the defaults, and "Reset all" resets everything. Editors
// ignore the mouse wheel unless they have the focus (the wheel scrolls the panel instead), so
// scrolling never changes a parameter by accident.
#pragma once

#include <map>
#include <string>

#include <QWidget>

#include "monoscope/params.h"

class QDoubleSpinBox;
class QSpinBox;
class QCheckBox;
class QComboBox;
class QScrollArea;

namespace monoscope::widgets {

class ParamPanel : public QWidget {
  Q_OBJECT
 public:
  explicit ParamPanel(QWidget* parent = nullptr);

  const ParamSet& params() const { return params_; }
  // Replaces every value (e.g. after loading a file) without emitting paramsChanged.
  void setParams(const ParamSet& p);
  // Sets one parameter by name through its editor, as a user would; false with why on error.
  bool setValue(const std::string& name, const std::string& text, std::string* why);
  // The editor of a parameter (for tests and focus), or nullptr.
  QWidget* editor(const std::string& name) const;
  // Shows only the parameters whose name or help contains `text` (case-insensitive; "" = all)
  // and the groups holding any; returns how many parameters are shown.
  int setFilter(const QString& text);
  bool isShown(const std::string& name) const;
  // Back to the defaults, emitting paramsChanged for each parameter that changed; return how
  // many changed. A reset the module's cross-checks refuse leaves that parameter as it was.
  int resetToDefault(const std::string& name);
  int resetGroup(const std::string& group);
  int resetAll();

 signals:
  // Emitted for each edit; `name` is the parameter that changed.
  void paramsChanged(const monoscope::ParamSet& params, const QString& name);

 private:
  void build();
  void onEdited(std::size_t index, double storedValue);
  void refreshEditor(std::size_t index);
  bool resetIndex(std::size_t index);
  bool eventFilter(QObject* o, QEvent* e) override;

  ParamSet params_;
  std::map<std::size_t, QWidget*> editors_;
  std::map<std::size_t, QWidget*> labels_;
  std::map<std::string, QWidget*> groups_;
  QScrollArea* scroll_ = nullptr;
  bool updating_ = false;
};

// Display conversion for angle units: the factor from stored to shown value and the suffix.
double displayFactor(const std::string& unit);
QString displayUnit(const std::string& unit);

}  // namespace monoscope::widgets
