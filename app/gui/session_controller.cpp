#include "session_controller.h"

#include <QCoreApplication>
#include <QMetaObject>
#include <QTimer>

#include "monoscope/error.h"
#include "monoscope/estimators.h"
#include "monoscope/simulator.h"

namespace monoscope::gui {

// Lives in the worker thread; owns the dataset and the session.
class SessionWorker : public QObject {
  Q_OBJECT
 public:
  SessionWorker(std::shared_ptr<std::atomic<bool>> cancel, std::shared_ptr<std::atomic<int>> pending,
                std::shared_ptr<std::atomic<bool>> stopped)
      : cancel_(std::move(cancel)), pending_(std::move(pending)), stopped_(std::move(stopped)) {}

  void open(const QString& path, bool demo, const ParamSet& params) {
    Busy b(this);
    try {
      std::string dir = path.toStdString();
      if (demo) {
        emit progress(0, 1, "generating the demo log");
        // The demo log is the default one whatever is being tuned: an estimator's parameter
        // (or the seed) changed in the panel never regenerates it.
        dir = ensureDemoLog(ParamSet(), [this](std::size_t d, std::size_t t) {
          emit progress(static_cast<int>(d), static_cast<int>(t), "generating the demo log");
          return !cancel_->load();
        });
      }
      std::shared_ptr<const Dataset> ds(openDataset(dir, DatasetOptions::fromParams(params)));
      if (ds->empty()) throw Error(dir + ": the log has no frames");
      auto session = makeSession(ds, params);
      // Only now replace the old session: a failed open keeps the previous one.
      session_ = std::move(session);
      dataset_ = ds;
      emit opened(ds, QString::fromStdString(dir));
      emitResult(session_->seek(0));
      scheduleAhead();
    } catch (const std::exception& e) {
      emit failed(QString::fromStdString(e.what()));
    }
  }

  void seek(long k) {
    Busy b(this);
    if (!session_) return;
    try {
      const auto total = static_cast<long>(session_->frameCount());
      k = std::max(0L, std::min(k, total - 1));
      emitResult(session_->seek(static_cast<std::size_t>(k), progressFn("seeking")));
      scheduleAhead();
    } catch (const std::exception& e) {
      emit failed(QString::fromStdString(e.what()));
    }
  }

  void setParams(const ParamSet& p, bool fromStart) {
    Busy b(this);
    if (!session_) return;
    try {
      // Back to the frame on screen first: a background run may have moved the session ahead,
      // and "from the current frame" means the frame the user sees.
      if (shown_ >= 0) session_->seek(static_cast<std::size_t>(shown_));
      // Another estimator or other session settings: a new session, run to the same frame.
      const SessionParams now = SessionParams::fromParams(session_->params());
      const SessionParams next = SessionParams::fromParams(p);
      if (now.session_estimator != next.session_estimator ||
          now.session_snapshot_every != next.session_snapshot_every ||
          now.session_cached_results != next.session_cached_results) {
        const long at = std::max(0L, session_->current());
        auto s = makeSession(dataset_, p);
        session_ = std::move(s);
        emitResult(session_->seek(static_cast<std::size_t>(at), progressFn("re-running")));
        scheduleAhead();
        return;
      }
      emitResult(session_->setParams(p, fromStart ? Session::Rerun::FromStart
                                                  : Session::Rerun::FromCurrentFrame,
                                     progressFn("re-running")));
      scheduleAhead();
    } catch (const std::exception& e) {
      emit failed(QString::fromStdString(e.what()));
    }
  }

 signals:
  void opened(std::shared_ptr<const monoscope::Dataset> dataset, QString path);
  void failed(QString message);
  void resultReady(std::shared_ptr<const monoscope::FrameResult> result, EstimateTrack track);
  void progress(int done, int total, QString what);
  void busyChanged(bool busy);

 private:
  // Background prefetch (session_prefetch): while no request is queued, compute the next
  // kAheadChunk frames past the computed prefix, without showing them; each chunk is a separate
  // event, so a request waits at most one chunk. The session's snapshots then cover the whole
  // computed part, and any later seek re-runs at most session_snapshot_every frames.
  static constexpr std::size_t kAheadChunk = 10;
  void scheduleAhead() {
    if (!session_ || !SessionParams::fromParams(session_->params()).session_prefetch) return;
    QTimer::singleShot(0, this, [this] { ahead(); });
  }
  void ahead() {
    if (!session_ || pending_->load() > 0 || cancel_->load()) return;
    const std::size_t from = session_->computedPrefix();
    if (from >= session_->frameCount()) return;
    try {
      session_->seek(std::min(from + kAheadChunk, session_->frameCount()) - 1,
                     [this](std::size_t, std::size_t) { return pending_->load() == 0 && !cancel_->load(); });
    } catch (const std::exception&) {
      return;  // the next request reports the problem
    }
    scheduleAhead();
  }
  struct Busy {
    explicit Busy(SessionWorker* w) : w_(w) {
      w_->cancel_->store(w_->stopped_->load());  // after stop(), cancelled before it starts
      emit w_->busyChanged(true);
    }
    ~Busy() {
      w_->pending_->fetch_sub(1);
      emit w_->busyChanged(false);
    }
    SessionWorker* w_;
  };
  ProgressCallback progressFn(const char* what) {
    return [this, what](std::size_t d, std::size_t t) {
      if (t > 20 && (d % 10 == 0 || d == t))
        emit progress(static_cast<int>(d), static_cast<int>(t), what);
      return !cancel_->load();
    };
  }
  static std::unique_ptr<Session> makeSession(const std::shared_ptr<const Dataset>& ds,
                                              const ParamSet& p) {
    const SessionParams sp = SessionParams::fromParams(p);
    return std::make_unique<Session>(makeEstimator(sp.session_estimator, ds), p, sp.sessionOptions());
  }
  void emitResult(std::shared_ptr<const FrameResult> r) {
    if (!r && session_) r = session_->result();  // cancelled: show where we stopped
    if (!r) return;
    auto track = std::make_shared<std::vector<FrameSummary>>(session_->summaries(r->frame));
    shown_ = static_cast<long>(r->frame);
    emit resultReady(std::move(r), std::move(track));
  }

  std::shared_ptr<std::atomic<bool>> cancel_;
  std::shared_ptr<std::atomic<int>> pending_;
  std::shared_ptr<std::atomic<bool>> stopped_;
  std::shared_ptr<const Dataset> dataset_;
  std::unique_ptr<Session> session_;
  long shown_ = -1;  // the frame of the last result emitted (the one on screen)
};

SessionController::SessionController(QObject* parent)
    : QObject(parent),
      cancel_(std::make_shared<std::atomic<bool>>(false)),
      pending_(std::make_shared<std::atomic<int>>(0)),
      stopped_(std::make_shared<std::atomic<bool>>(false)) {
  qRegisterMetaType<std::shared_ptr<const monoscope::FrameResult>>();
  qRegisterMetaType<std::shared_ptr<const monoscope::Dataset>>();
  qRegisterMetaType<monoscope::ParamSet>();
  qRegisterMetaType<EstimateTrack>();
  worker_ = new SessionWorker(cancel_, pending_, stopped_);
  worker_->moveToThread(&thread_);
  connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
  connect(worker_, &SessionWorker::opened, this, &SessionController::opened);
  connect(worker_, &SessionWorker::failed, this, &SessionController::failed);
  connect(worker_, &SessionWorker::resultReady, this, &SessionController::resultReady);
  connect(worker_, &SessionWorker::progress, this, &SessionController::progress);
  connect(worker_, &SessionWorker::busyChanged, this, &SessionController::busyChanged);
  thread_.start();
}

SessionController::~SessionController() {
  cancel_->store(true);
  thread_.quit();
  thread_.wait();
}

void SessionController::open(const QString& path, const ParamSet& params) {
  pending_->fetch_add(1);
  QMetaObject::invokeMethod(worker_, [w = worker_, path, params] { w->open(path, false, params); });
}

void SessionController::openDemo(const ParamSet& params) {
  pending_->fetch_add(1);
  QMetaObject::invokeMethod(worker_, [w = worker_, params] { w->open({}, true, params); });
}

void SessionController::seek(long frame) {
  pending_->fetch_add(1);
  QMetaObject::invokeMethod(worker_, [w = worker_, frame] { w->seek(frame); });
}

void SessionController::setParams(const ParamSet& params, bool fromStart) {
  pending_->fetch_add(1);
  QMetaObject::invokeMethod(worker_, [w = worker_, params, fromStart] { w->setParams(params, fromStart); });
}

void SessionController::cancel() { cancel_->store(true); }

void SessionController::stop() {
  stopped_->store(true);
  cancel_->store(true);
}

void SessionController::waitIdle() {
  while (pending_->load() > 0) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    QThread::msleep(1);
  }
  QCoreApplication::processEvents();  // deliver the last signals
}

}  // namespace monoscope::gui

#include "session_controller.moc"
