#include "mocapseg/sinks/live_clips.hpp"

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <utility>

namespace mocapseg::sinks {

LiveClips::LiveClips(std::string folder, std::string take, ClipFormat format)
    : folder_(std::move(folder)), take_(std::move(take)), format_(std::move(format)) {
  writer_ = std::thread([this] { run(); });
}

LiveClips::~LiveClips() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  writer_.join();
}

void LiveClips::update(const Eigen::Ref<const ChannelRows>& rows,
                       const std::vector<Interval>& segments) {
  std::vector<Job> jobs;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const Interval& segment = segments[k];
    if (k < queued_.size() && queued_[k] == segment) continue;
    require_clip_within(take_, rows.rows(), segment);
    jobs.push_back({k, ChannelRows(rows.middleRows(segment.start, segment.length()))});
  }
  for (std::size_t k = segments.size(); k < queued_.size(); ++k) jobs.push_back({k, std::nullopt});
  queued_ = segments;
  if (jobs.empty()) return;
  {
    std::lock_guard lock(mutex_);
    for (Job& job : jobs) jobs_.push_back(std::move(job));
  }
  changed_.notify_all();
}

void LiveClips::wait_written() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [this] { return jobs_.empty() && !busy_; });
}

void LiveClips::flush() {
  wait_written();
  std::lock_guard lock(mutex_);
  if (failures_ == 0) return;
  const std::string first = std::exchange(first_failure_, {});
  const std::uint64_t more = std::exchange(failures_, 0) - 1;
  throw std::runtime_error(more == 0 ? first
                                     : first + " (and " + std::to_string(more) +
                                           " more clip writes failed, each named above)");
}

std::uint64_t LiveClips::files_written() const {
  std::lock_guard lock(mutex_);
  return files_written_;
}

void LiveClips::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
    if (jobs_.empty()) return;  // stopping, and every job done
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    busy_ = true;
    lock.unlock();
    std::string failure;
    try {
      perform(job);
    } catch (const std::exception& e) {
      failure = e.what();
      // Said at once, while the take goes on: the operator can free the disk before the end.
      std::fprintf(stderr, "mocapseg-clips: %s\n", failure.c_str());
    }
    lock.lock();
    busy_ = false;
    if (failure.empty()) {
      if (job.frames) ++files_written_;
    } else if (failures_++ == 0) {
      first_failure_ = std::move(failure);
    }
    changed_.notify_all();
  }
}

void LiveClips::perform(const Job& job) {
  const std::string path = clip_path(folder_, take_, format_, job.index);
  std::error_code error;
  if (!job.frames) {
    if (!std::filesystem::remove(path, error) && error)
      throw std::runtime_error(path + ": cannot remove the clip (" + error.message() + ")");
    return;
  }
  if (!std::filesystem::create_directories(folder_, error) && error)
    throw std::runtime_error(path + ": cannot write the clip (" + folder_ + ": " +
                             error.message() + ")");
  write_clip(path, format_, *job.frames);
}

}  // namespace mocapseg::sinks
