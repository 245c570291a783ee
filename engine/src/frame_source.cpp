#include "spir/engine/frame_source.h"

#include "frame_work.h"
#include "spir/util/parallel.h"

#include <tbb/parallel_pipeline.h>

#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace spir {

struct FrameSource::Token {
  std::uint64_t index = 0;
  cv::Mat frame;
  FrameWork work;
};

namespace {

FrameSourceSettings checked(FrameSourceSettings s) {
  if (!(s.rate > 0.0) || !std::isfinite(s.rate)) {
    throw std::invalid_argument("FrameSource: rate must be a positive number of Hz");
  }
  if (s.width < Engine::kMinOutputSize || s.height < Engine::kMinOutputSize) {
    throw std::invalid_argument("FrameSource: the output must be at least 16x16 pixels");
  }
  if (s.type != CV_8UC3 && s.type != CV_8UC4) {
    throw std::invalid_argument("FrameSource: type must be CV_8UC3 or CV_8UC4");
  }
  if (s.max_live_frames < 1)
    throw std::invalid_argument("FrameSource: max_live_frames must be >= 1");
  if (!s.clock) s.clock = [] { return StationClock::now(); };
  return s;
}

}  // namespace

FrameSource::FrameSource(Engine& engine, FrameSourceSettings settings, Sink sink)
    : engine_(engine), settings_(checked(std::move(settings))), sink_(std::move(sink)) {
  if (!sink_) throw std::invalid_argument("FrameSource: the sink is empty");
  resize(settings_.width, settings_.height);
  tokens_ = std::make_unique<Token[]>(settings_.max_live_frames);
  for (std::size_t i = 0; i < settings_.max_live_frames; ++i) {
    tokens_[i].frame.create(settings_.height, settings_.width, settings_.type);
  }
}

FrameSource::~FrameSource() {
  try {
    stop();
  } catch (const std::exception&) {
    // A destructor cannot report it; stop() called explicitly would have.
  }
}

void FrameSource::resize(int width, int height) {
  if (width < Engine::kMinOutputSize || height < Engine::kMinOutputSize) {
    throw std::invalid_argument("FrameSource::resize: the output must be at least 16x16 pixels");
  }
  size_ = static_cast<std::uint64_t>(width) << 32 | static_cast<std::uint32_t>(height);
}

FrameSourceStats FrameSource::stats() const {
  return {started_.load(), delivered_.load(), dropped_.load()};
}

void FrameSource::start() {
  if (running_.exchange(true)) throw std::logic_error("FrameSource: already running");
  if (thread_.joinable()) thread_.join();  // a previous start() that ended by itself
  stop_ = false;
  thread_ = std::thread([this] {
    try {
      loop(0);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = std::current_exception();
    }
    running_ = false;
  });
}

void FrameSource::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  std::exception_ptr error;
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    std::swap(error, error_);
  }
  if (error) std::rethrow_exception(error);
}

void FrameSource::run(std::uint64_t frames) {
  if (running_.exchange(true)) throw std::logic_error("FrameSource: already running");
  stop_ = false;
  try {
    loop(frames == 0 ? 0 : started_.load() + frames);
  } catch (...) {
    running_ = false;
    throw;
  }
  running_ = false;
}

void FrameSource::loop(std::uint64_t limit) {
  have_tick_ = false;
  if constexpr (detail::kThreadSanitizer) {
    runThreads(limit);  // TSan cannot see libtbb's hand-offs (spir/util/parallel.h)
  } else {
    runTbb(limit);
  }
}

FrameSource::Token* FrameSource::admit(std::uint64_t limit) {
  if (stop_.load() || (limit != 0 && started_.load() >= limit)) return nullptr;
  StationTime now = settings_.clock();
  if (settings_.paced) {
    const Seconds period(1.0 / settings_.rate);
    if (!have_tick_) {
      next_tick_ = now;
      have_tick_ = true;
    }
    if (now < next_tick_) {
      std::this_thread::sleep_for(next_tick_ - now);
      now = settings_.clock();
    }
    // Ticks missed while the pipeline or the sink was behind are skipped.
    const double late = (now - next_tick_) / period;
    if (late >= 1.0) {
      const double missed = std::floor(late);
      dropped_ += static_cast<std::uint64_t>(missed);
      next_tick_ += missed * period;
    }
    next_tick_ += period;
    if (stop_.load()) return nullptr;
  }
  const std::uint64_t index = started_++;
  // Frames leave in order and at most max_live_frames are in flight, so this
  // slot's previous frame is through.
  Token& token = tokens_[index % settings_.max_live_frames];
  token.index = index;
  const std::uint64_t size = size_.load();
  token.frame.create(static_cast<int>(size & 0xffffffffu), static_cast<int>(size >> 32),
                     settings_.type);  // allocates only when the size changed
  token.work.target = &token.frame;
  engine_.plan(now, token.work);
  return &token;
}

void FrameSource::deliver(Token& token) {
  // Latest wins: an old frame is not shown when a newer one is already done.
  const bool superseded = settings_.paced && newest_finished_.load() > token.index + 1 &&
                          settings_.clock() - token.work.info.t > Seconds(1.0 / settings_.rate);
  if (superseded) {
    ++dropped_;
    return;
  }
  sink_(token.frame, token.work.info);
  ++delivered_;
}

void FrameSource::runTbb(std::uint64_t limit) {
  const auto finished = [this](const Token& t) {
    std::uint64_t seen = newest_finished_.load();
    while (seen < t.index + 1 && !newest_finished_.compare_exchange_weak(seen, t.index + 1)) {
    }
  };
  tbb::parallel_pipeline(
      settings_.max_live_frames,
      tbb::make_filter<void, Token*>(tbb::filter_mode::serial_in_order,
                                     [this, limit](tbb::flow_control& control) -> Token* {
                                       Token* token = admit(limit);
                                       if (!token) control.stop();
                                       return token;
                                     }) &
          tbb::make_filter<Token*, Token*>(tbb::filter_mode::parallel,
                                           [this](Token* t) {
                                             engine_.prepare(t->work);
                                             return t;
                                           }) &
          tbb::make_filter<Token*, Token*>(tbb::filter_mode::serial_in_order,
                                           [this](Token* t) {
                                             engine_.cast(t->work);
                                             return t;
                                           }) &
          tbb::make_filter<Token*, Token*>(tbb::filter_mode::parallel,
                                           [this, finished](Token* t) {
                                             engine_.finish(t->work);
                                             finished(*t);
                                             return t;
                                           }) &
          tbb::make_filter<Token*, void>(tbb::filter_mode::serial_in_order,
                                         [this](Token* t) { deliver(*t); }));
}

namespace {

// runThreads()'s bounded queue of frames between its two threads: at most
// `capacity` in flight, from push() until the consumer's release().
template <typename T>
class Handoff {
 public:
  explicit Handoff(std::size_t capacity) : capacity_(capacity) {}

  void waitForRoom() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return in_flight_ < capacity_; });
  }
  void push(T* item) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++in_flight_;
    ready_.push_back(item);
    changed_.notify_all();
  }
  /// The next item; null once closed and drained.
  T* pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return !ready_.empty() || closed_; });
    if (ready_.empty()) return nullptr;
    T* item = ready_.front();
    ready_.pop_front();
    return item;
  }
  void release() {
    std::lock_guard<std::mutex> lock(mutex_);
    --in_flight_;
    changed_.notify_all();
  }
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    changed_.notify_all();
  }
  /// The consumer has failed: what waits is dropped and the producer freed.
  void abandon() {
    std::lock_guard<std::mutex> lock(mutex_);
    in_flight_ = 0;
    ready_.clear();
    changed_.notify_all();
  }

 private:
  const std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<T*> ready_;
  std::size_t in_flight_ = 0;
  bool closed_ = false;
};

}  // namespace

void FrameSource::runThreads(std::uint64_t limit) {
  // Two stages on two threads: snapshot, prepare and cast here; finish and
  // the sink on the helper.
  Handoff<Token> handoff(settings_.max_live_frames);
  std::exception_ptr helper_error;
  std::thread helper([&] {
    try {
      while (Token* t = handoff.pop()) {
        engine_.finish(t->work);
        newest_finished_ = t->index + 1;
        deliver(*t);
        handoff.release();
      }
    } catch (...) {
      helper_error = std::current_exception();
      stop_ = true;  // admit() starts no more frames
      handoff.abandon();
    }
  });
  std::exception_ptr error;
  try {
    for (;;) {
      handoff.waitForRoom();
      Token* t = admit(limit);
      if (!t) break;
      engine_.prepare(t->work);
      engine_.cast(t->work);
      handoff.push(t);
    }
  } catch (...) {
    error = std::current_exception();
  }
  handoff.close();
  helper.join();
  if (error) std::rethrow_exception(error);
  if (helper_error) std::rethrow_exception(helper_error);
}

}  // namespace spir
