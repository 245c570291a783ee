#pragma once
// spir::FrameSource: display frames from an Engine at a target rate, through
// a pipeline that keeps both cores busy, handed to a callback.
//
// Each frame passes the engine's stages as a tbb::parallel_pipeline:
//
//   snapshot   serial in order   newest state, background selection, zoom, HUD ages
//   prepare    parallel          decoded background (a cache miss decodes here), zoom resample
//   cast       serial in order   steer the wheels, ray-cast the robot (tiles in parallel)
//   finish     parallel          guide lines, compositing by depth, the HUD
//   sink       serial in order   your callback (write a video, show a window, ...)
//
// At most `max_live_frames` frames are in flight; each owns its buffers, so
// nothing is allocated per frame once they are sized. Latest wins: a display
// tick that comes while the pipeline or the sink is behind is skipped, and a
// finished frame that is older than a period when a newer one is already done
// is not handed on; both are counted as dropped, and nothing queues without
// bound. Image ingest and JPEG validation stay on the producers' threads
// (Engine::pushImage), off the frame path.
//
// In ThreadSanitizer builds the same stages run on two std::threads with the
// same token bound (Debian's oneTBB is not instrumented: spir's one policy
// for it, util's parallel.h).
//
// Thread safety: start(), stop(), run() and stats() may be called from any
// thread; run() and start() must not overlap. While a source runs, the
// engine's pushImage()/pushState() may be called from any threads, but not
// its renderFrame(). The sink is called from one thread at a time, in frame
// order; its `frame` is valid only during the call (the buffer is reused).
//
// Ownership: the source references the engine (which must outlive it) and
// owns the frame buffers and the callback.

#include "spir/engine/engine.h"

#include <opencv2/core/mat.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

namespace spir {

struct FrameSourceSettings {
  double rate = 30.0;  ///< Hz, display ticks (> 0)
  int width = 1280;    ///< output size, pixels
  int height = 720;
  int type = CV_8UC3;               ///< CV_8UC3 (BGR) or CV_8UC4 (BGRA)
  std::size_t max_live_frames = 3;  ///< frames in flight, >= 1
  /// false: no pacing and no dropping, as fast as the machine allows (benchmarks).
  bool paced = true;
  /// The display clock whose times the frames carry; empty: StationClock::now.
  /// Pacing sleeps in real time, so a replacement must advance like it.
  std::function<StationTime()> clock;
};

struct FrameSourceStats {
  std::uint64_t started = 0;    ///< frames that entered the pipeline
  std::uint64_t delivered = 0;  ///< frames handed to the sink
  std::uint64_t dropped = 0;    ///< ticks skipped plus finished frames superseded
};

class FrameSource {
 public:
  using Sink = std::function<void(const cv::Mat& frame, const FrameInfo& info)>;

  /// Throws std::invalid_argument for a non-positive rate or size, zero
  /// tokens, an unsupported type or an empty sink.
  FrameSource(Engine& engine, FrameSourceSettings settings, Sink sink);
  /// Stops and joins.
  ~FrameSource();
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  /// Runs the pipeline on a thread of its own until stop().
  void start();
  /// Ends the pipeline after the frames in flight; idempotent. An exception
  /// thrown by a stage or the sink on the start() thread is rethrown here.
  void stop();
  /// Runs the pipeline on the calling thread until `frames` frames have
  /// started (0: until stop() from another thread), then returns once they
  /// are through. Exceptions from a stage or the sink propagate.
  void run(std::uint64_t frames);

  /// Frames that start from now on have this size (pixels, each at least
  /// Engine::kMinOutputSize); frames in flight keep theirs. E.g. from a
  /// window's resize handler. Throws std::invalid_argument for a smaller
  /// size. Thread-safe.
  void resize(int width, int height);

  FrameSourceStats stats() const;
  bool running() const { return running_.load(); }

 private:
  struct Token;
  void loop(std::uint64_t limit);     // runs the pipeline until the limit or stop()
  Token* admit(std::uint64_t limit);  // the input stage's pacing and planning
  void deliver(Token& token);         // the sink stage
  void runTbb(std::uint64_t limit);
  void runThreads(std::uint64_t limit);

  Engine& engine_;
  FrameSourceSettings settings_;
  Sink sink_;
  std::unique_ptr<Token[]> tokens_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> started_{0};
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> newest_finished_{0};  // 1 + index of the newest finished frame
  std::atomic<std::uint64_t> size_{0};  // the size of frames to start: width << 32 | height
  StationTime next_tick_;
  bool have_tick_ = false;
  std::thread thread_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

}  // namespace spir
