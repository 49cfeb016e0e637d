// Runs the Session (core) in a worker thread so the UI stays responsive: opening a log,
// generating the demo, seeking, re-running after a parameter change. Every request is queued
// to the worker; long work reports progress and can be cancelled. Results come back as
// core's per-frame result structs (shared, immutable).
#pragma once

#include <atomic>
#include <memory>
#include <vector>

#include <QObject>
#include <QString>
#include <QThread>

#include "monoscope/dataset.h"
#include "monoscope/params.h"
#include "monoscope/session.h"

Q_DECLARE_METATYPE(std::shared_ptr<const monoscope::FrameResult>)
Q_DECLARE_METATYPE(std::shared_ptr<const monoscope::Dataset>)
Q_DECLARE_METATYPE(monoscope::ParamSet)
using EstimateTrack = std::shared_ptr<const std::vector<monoscope::FrameSummary>>;
Q_DECLARE_METATYPE(EstimateTrack)

namespace monoscope::gui {

class SessionWorker;

class SessionController : public QObject {
  Q_OBJECT
 public:
  explicit SessionController(QObject* parent = nullptr);
  ~SessionController() override;

  // Requests (asynchronous; answered by the signals below).
  void open(const QString& path, const ParamSet& params);  // "" + demo=true: the demo log
  void openDemo(const ParamSet& params);
  void seek(long frame);
  void setParams(const ParamSet& params, bool fromStart);
  // Cancels the running long operation (seek, re-run, demo generation).
  void cancel();

  // Cancels the running operation and every one queued after it, for good (the window is
  // closing: SIGINT / SIGTERM). Work stops at the next frame boundary.
  void stop();

  // Blocks until every queued request has been handled (headless runs and tests).
  void waitIdle();

 signals:
  void opened(std::shared_ptr<const monoscope::Dataset> dataset, QString path);
  void failed(QString message);  // the previous session stays open
  // The result of the frame now current, and the estimates of every frame up to it.
  void resultReady(std::shared_ptr<const monoscope::FrameResult> result, EstimateTrack track);
  void progress(int done, int total, QString what);
  void busyChanged(bool busy);

 private:
  QThread thread_;
  SessionWorker* worker_;
  std::shared_ptr<std::atomic<bool>> cancel_;
  std::shared_ptr<std::atomic<int>> pending_;
  std::shared_ptr<std::atomic<bool>> stopped_;  // stop(): every request is cancelled at once
};

}  // namespace monoscope::gui
