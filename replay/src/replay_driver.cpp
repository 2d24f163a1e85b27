#include "mocapseg/replay/replay_driver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mocapseg/bvh.hpp"
#include "mocapseg/types.hpp"

namespace mocapseg::replay {

namespace {

using Clock = std::chrono::steady_clock;

/// Fills in the defaults (fps 0, to -1) and checks the result against the take.
ReplayOptions checked(ReplayOptions options, const Skeleton& skeleton, const Motion& motion) {
  if (motion.channels.cols() != skeleton.channels)
    throw std::invalid_argument("replay: the motion has " + std::to_string(motion.channels.cols()) +
                                " channels per frame, the skeleton " +
                                std::to_string(skeleton.channels));
  if (motion.frames() == 0) throw std::invalid_argument("replay: the motion has no frames");
  if (options.fps == 0) options.fps = kCmuFps;
  if (!(options.fps > 0) || !std::isfinite(options.fps))
    throw std::invalid_argument("replay: fps must be positive, got " + std::to_string(options.fps));
  if (options.speed != 0 && !(options.speed >= kMinSpeed && options.speed <= kMaxSpeed)) {
    std::ostringstream message;
    message << "replay: speed must be 0 (as fast as possible) or " << speed_range() << ", got "
            << options.speed;
    throw std::invalid_argument(message.str());
  }
  if (options.to == -1) options.to = motion.frames() - 1;
  if (options.from < 0 || options.from > options.to || options.to >= motion.frames())
    throw std::invalid_argument("replay: frame range " + std::to_string(options.from) + ".." +
                                std::to_string(options.to) + " is not within the take's 0.." +
                                std::to_string(motion.frames() - 1));
  return options;
}

ReplayOptions at_rate(ReplayOptions options, double fps) {
  options.fps = fps;
  return options;
}

RecordedTake read_bvh_take(const TakeFiles& files) {
  if (!files.asf.empty() || !files.amc.empty())
    throw std::invalid_argument("take: the BVH file " + files.bvh +
                                " holds its own skeleton and motion; got also '" +
                                (files.asf.empty() ? files.amc : files.asf) + "'");
  BvhTake bvh = read_bvh(files.bvh);
  if (files.frames > 0 && files.frames < bvh.motion.frames())
    bvh.motion.channels.conservativeResize(files.frames, Eigen::NoChange);
  RecordedTake take;
  take.fps = bvh.fps();
  if (take.fps > kMaxFrameRate && files.fps == 0) {
    std::ostringstream message;
    message << files.bvh << ": Frame Time " << bvh.layout.frame_time << " s is " << take.fps
            << " frames per second, above the " << kMaxFrameRate
            << " a take may have; give the take's rate with --fps";
    throw std::invalid_argument(message.str());
  }
  take.skeleton = std::move(bvh.skeleton);
  take.motion = std::move(bvh.motion);
  take.bvh_layout = std::move(bvh.layout);
  return take;
}

RecordedTake read_acclaim_take(const TakeFiles& files) {
  if (files.asf.empty() || files.amc.empty())
    throw std::invalid_argument("take: give an ASF skeleton with its AMC motion, or a BVH file");
  RecordedTake take;
  take.skeleton = read_asf(files.asf);
  take.motion = read_amc(files.amc, take.skeleton, files.frames);
  return take;
}

}  // namespace

std::string speed_range() {
  std::ostringstream range;
  range << kMinSpeed << " .. " << kMaxSpeed;
  return range.str();
}

RecordedTake read_take(const TakeFiles& files) {
  RecordedTake take = files.bvh.empty() ? read_acclaim_take(files) : read_bvh_take(files);
  if (files.fps > 0) {
    take.fps = files.fps;
    take.bvh_layout.frame_time = 1.0 / files.fps;  // a given rate corrects the file's in clips
  }
  return take;
}

ReplayDriver::ReplayDriver(Skeleton skeleton, Motion motion, ReplayOptions options,
                           BvhLayout bvh_layout)
    : skeleton_(std::move(skeleton)),
      motion_(std::move(motion)),
      options_(checked(options, skeleton_, motion_)),
      bvh_layout_(std::move(bvh_layout)),
      pacing_errors_(static_cast<std::size_t>(options_.to - options_.from + 1)) {}

ReplayDriver::ReplayDriver(RecordedTake take, ReplayOptions options)
    : ReplayDriver(std::move(take.skeleton), std::move(take.motion), at_rate(options, take.fps),
                   std::move(take.bvh_layout)) {}

ReplayDriver::~ReplayDriver() { stop(); }

void ReplayDriver::start(Callback callback) {
  const auto reset = [this] {
    stop_requested_.store(false, std::memory_order_relaxed);
    frames_sent_.store(0, std::memory_order_relaxed);
    recorded_ = 0;
    const std::lock_guard lock(mutex_);
    last_error_.clear();
  };
  thread_.start("mocapseg-replay", "replay: start() while a replay is running", reset,
                [this, callback = std::move(callback)] { run(callback); });
}

void ReplayDriver::request_stop() {
  {
    // Set under the mutex: a thread between checking the flag and starting its wait would
    // otherwise miss the notification and sleep until its deadline.
    const std::lock_guard lock(mutex_);
    stop_requested_.store(true, std::memory_order_relaxed);
  }
  wake_.notify_all();
}

void ReplayDriver::stop() {
  request_stop();
  thread_.join();
}

void ReplayDriver::wait() { thread_.join(); }

SourceStatus ReplayDriver::status() const {
  SourceStatus status;
  status.running = thread_.running();
  status.connected = status.running;
  status.frames = frames_sent_.load(std::memory_order_relaxed);
  const std::lock_guard lock(mutex_);
  status.last_error = last_error_;
  return status;
}

std::span<const double> ReplayDriver::pacing_errors() const {
  // running() is cleared (release) after the thread's last write to the errors.
  if (thread_.running())
    throw std::logic_error("replay: pacing_errors() while the replay runs");
  return {pacing_errors_.data(), recorded_};
}

void ReplayDriver::run(const Callback& callback) noexcept {
  try {
    play(callback);
  } catch (const std::exception& error) {
    const std::lock_guard lock(mutex_);
    last_error_ = error.what();
  } catch (...) {
    const std::lock_guard lock(mutex_);
    last_error_ = "unknown exception";
  }
}

void ReplayDriver::play(const Callback& callback) {
  const bool paced = options_.speed > 0;
  const double seconds_per_frame = paced ? 1.0 / (options_.fps * options_.speed) : 0.0;
  const Clock::time_point start = Clock::now();
  std::int64_t handed_over = 0;  // k: frames of this run so far, over every pass
  do {
    for (int frame = options_.from; frame <= options_.to; ++frame, ++handed_over) {
      Clock::time_point deadline;
      if (paced) {
        deadline =
            start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                        static_cast<double>(handed_over) * seconds_per_frame));
        std::unique_lock lock(mutex_);
        if (wake_.wait_until(lock, deadline,
                             [&] { return stop_requested_.load(std::memory_order_relaxed); }))
          return;
      } else if (stop_requested_.load(std::memory_order_relaxed)) {
        return;
      }
      const Clock::time_point now = Clock::now();
      if (paced) {
        const auto index = static_cast<std::size_t>(frame - options_.from);
        pacing_errors_[index] = std::chrono::duration<double>(now - deadline).count();
        recorded_ = std::max(recorded_, index + 1);
      }
      callback(Frame{motion_.channels.row(frame).data(), frame, steady_seconds(now)});
      frames_sent_.fetch_add(1, std::memory_order_relaxed);
    }
  } while (options_.loop);
}

}  // namespace mocapseg::replay
