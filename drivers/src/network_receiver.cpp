#include "mocapseg/drivers/network_receiver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "receiver_core.hpp"

namespace mocapseg::drivers {

namespace detail {

namespace {
constexpr double kUnitTolerance = 0.01;  // float32 unit quaternions are within 1e-6
}  // namespace

ReceiverImpl::ReceiverImpl(Skeleton skeleton, std::string thread_name, std::string peer)
    : peer_(std::move(peer)),
      skeleton_(std::move(skeleton)),
      thread_name_(std::move(thread_name)),
      mapper_(skeleton_),
      poses_(skeleton_.bones.size()),
      streamed_(skeleton_.bones.size()),
      channels_(static_cast<std::size_t>(skeleton_.channels)) {}

ReceiverImpl::~ReceiverImpl() { stop(); }

void ReceiverImpl::start(FrameSource::Callback callback) {
  // Once only: a stopped io_context keeps the reads it had pending, so a second run would read
  // each socket twice over.
  if (started_) throw std::logic_error(peer_ + ": already started");
  started_ = true;
  callback_ = std::move(callback);
  thread_.start(
      thread_name_.c_str(), "already started", [this] { frames_.store(0); }, [this] { run(); });
}

void ReceiverImpl::stop() {
  io_.stop();  // thread-safe; from the callback it only asks
  thread_.join();
}

void ReceiverImpl::wait() { thread_.join(); }

void ReceiverImpl::run() noexcept {
  try {
    begin();
    io_.run();
  } catch (const std::exception& e) {
    report(e.what());
  } catch (...) {
    report("unknown exception");
  }
  connected_.store(false);
}

SourceStatus ReceiverImpl::status() const {
  SourceStatus status;
  status.running = thread_.running();
  status.connected = connected_.load();
  status.frames = frames_.load();
  status.dropped = lost_.load();
  std::lock_guard lock(mutex_);
  status.last_error = last_error_;
  return status;
}

PacketCounts ReceiverImpl::counts() const {
  return {packets_.load(),    rejected_.load(),         lost_.load(),      late_.load(),
          duplicates_.load(), other_characters_.load(), incomplete_.load()};
}

std::string ReceiverImpl::peer() const {
  std::lock_guard lock(mutex_);
  return frame_sender_name_.empty() ? peer_ : peer_ + " (frames from " + frame_sender_name_ + ")";
}

void ReceiverImpl::report(const std::string& problem) {
  std::lock_guard lock(mutex_);
  last_error_ = peer_ + ": " + problem;
}

void ReceiverImpl::finish() noexcept { io_.stop(); }

void ReceiverImpl::set_map(SegmentMap map) {
  map_ = std::move(map);
  mapped_segments_.clear();
  const int mapped = map_.mapped();
  for (int id = 0; std::ssize(mapped_segments_) < mapped; ++id)
    if (map_.bone(id) >= 0) mapped_segments_.push_back(id);
}

void ReceiverImpl::begin_pose() noexcept { std::fill(streamed_.begin(), streamed_.end(), 0); }

void ReceiverImpl::set_segment(int id, const float* position, const float* wxyz) noexcept {
  const int bone = map_.bone(id);
  if (bone < 0) return;
  const auto b = static_cast<std::size_t>(bone);
  const Eigen::Matrix3d& axes = map_.axes();
  const Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  // An untracked NatNet bone comes as zeros; such a segment is left out (follows its parent).
  if (!(std::abs(q.norm() - 1.0) < kUnitTolerance)) return;
  if (!std::isfinite(position[0]) || !std::isfinite(position[1]) || !std::isfinite(position[2])) {
    report("segment " + std::to_string(id) + " has a non-finite position; left out");
    return;
  }
  poses_[b].orientation =
      Eigen::Quaterniond(axes * q.normalized().toRotationMatrix() * axes.transpose());
  poses_[b].position = axes * Eigen::Vector3f(position[0], position[1], position[2]).cast<double>();
  streamed_[b] = 1;
}

std::string ReceiverImpl::missing_segment() const {
  for (const int id : mapped_segments_) {
    const int bone = map_.bone(id);
    if (streamed_[static_cast<std::size_t>(bone)] == 0)
      return "no segment " + std::to_string(id) + " (" +
             skeleton_.bones[static_cast<std::size_t>(bone)].name + ")";
  }
  return {};
}

void ReceiverImpl::note_frame_sender(const udp::endpoint& sender) {
  if (sender == frame_sender_) return;  // the usual case: one sender, named once
  frame_sender_ = sender;
  std::lock_guard lock(mutex_);
  frame_sender_name_ = sender.address().to_string() + ":" + std::to_string(sender.port());
}

void ReceiverImpl::hand_over() noexcept {
  mapper_.to_channels(poses_, streamed_, channels_.data());
  const Frame frame{channels_.data(), static_cast<int>(frames_.load()), steady_seconds()};
  try {
    callback_(frame);
  } catch (const std::exception& e) {
    report(std::string("frame callback: ") + e.what());
    finish();
    return;
  }
  frames_.fetch_add(1);
}

}  // namespace detail

NetworkReceiver::NetworkReceiver(std::unique_ptr<detail::ReceiverImpl> impl)
    : impl_(std::move(impl)) {}
NetworkReceiver::~NetworkReceiver() { impl_->stop(); }
void NetworkReceiver::start(Callback callback) { impl_->start(std::move(callback)); }
void NetworkReceiver::stop() { impl_->stop(); }
void NetworkReceiver::wait() { impl_->wait(); }
SourceStatus NetworkReceiver::status() const { return impl_->status(); }
const Skeleton& NetworkReceiver::skeleton() const { return impl_->skeleton(); }
PacketCounts NetworkReceiver::counts() const { return impl_->counts(); }
std::string NetworkReceiver::diagnostics() const {
  const PacketCounts c = counts();
  std::string line = std::to_string(c.packets) + " packets; " + std::to_string(c.lost) + " lost, " +
                     std::to_string(c.late) + " late, " + std::to_string(c.duplicates) +
                     " duplicate, " + std::to_string(c.rejected) + " rejected";
  // Datagrams that decoded and still made no frame: without these a run that followed nothing
  // would read as a quiet network.
  if (c.other_characters > 0)
    line += ", " + std::to_string(c.other_characters) +
            " of other characters (only character 0 is followed)";
  if (c.incomplete > 0)
    line +=
        ", " + std::to_string(c.incomplete) + " incomplete samples (not all their datagrams came)";
  return line;
}
std::string NetworkReceiver::peer() const { return impl_->peer(); }
std::string NetworkReceiver::why_no_frames() const {
  return impl_->peer() + ": " + impl_->why_no_frames();
}
std::uint16_t NetworkReceiver::local_port() const { return impl_->local_port(); }

}  // namespace mocapseg::drivers
