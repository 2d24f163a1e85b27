// The Xsens MVN receiver: listens where MVN's network streamer sends (UDP), decodes each datagram,
// reassembles samples and hands over each complete one that is a pose: its segment ids valid and
// each given once, every segment the mapping drives among them. Only character 0 is followed (the
// first actor in a multi-person capture); other characters' datagrams are counted.
#include <array>
#include <boost/asio/ip/address.hpp>
#include <memory>
#include <string>
#include <string_view>

#include "mocapseg/drivers/mvn_protocol.hpp"
#include "mocapseg/drivers/network_receiver.hpp"
#include "receiver_core.hpp"

namespace mocapseg::drivers {

namespace {

using detail::udp;
namespace asio = detail::asio;

SegmentMap mvn_map(const Skeleton& skeleton, MvnMapping mapping) {
  return mapping == MvnMapping::mvn ? SegmentMap::mvn(skeleton)
                                    : SegmentMap::skeleton_order(skeleton, 1);
}

/// How messages name the receiver: the address it listens on.
std::string mvn_peer(const std::string& host, std::uint16_t port) {
  return "MVN " + host + ":" + std::to_string(port);
}

/// The highest segment id a sample may carry: MVN's own, or one per bone of the skeleton.
std::int32_t max_segment_id(const Skeleton& skeleton, MvnMapping mapping) {
  return mapping == MvnMapping::mvn ? mvn::kMaxMvnSegmentId
                                    : static_cast<std::int32_t>(skeleton.bones.size());
}

class MvnReceiver final : public detail::ReceiverImpl {
 public:
  MvnReceiver(Skeleton skeleton, MvnMapping mapping, const ReceiverOptions& options)
      : ReceiverImpl(std::move(skeleton), "mocapseg-mvn", mvn_peer(options.host, options.port)),
        socket_(io_),
        max_segment_id_(max_segment_id(this->skeleton(), mapping)) {
    set_map(mvn_map(this->skeleton(), mapping));
    try {
      const udp::endpoint at(asio::ip::make_address(options.host), options.port);
      socket_.open(at.protocol());
      detail::enlarge_receive_buffer(socket_);
      socket_.bind(at);
    } catch (const std::exception& e) {
      throw std::runtime_error(peer_ + ": cannot listen: " + e.what());
    }
    peer_ = mvn_peer(options.host, local_port());  // with port 0, the one bound
  }
  ~MvnReceiver() override { stop(); }

  [[nodiscard]] std::uint16_t local_port() const override {
    return socket_.local_endpoint().port();
  }

  [[nodiscard]] std::string why_no_frames() const override {
    const std::int64_t datagrams = packets_.load();
    if (datagrams == 0) return "no datagram arrived";
    return std::to_string(datagrams) +
           " datagrams arrived, none of them completing a pose of character 0";
  }

 private:
  void begin() override { receive(); }

  void receive() {
    socket_.async_receive_from(asio::buffer(buffer_), sender_,
                               [this](const detail::error_code& ec, std::size_t bytes) {
                                 if (ec == asio::error::operation_aborted) return;
                                 if (ec)
                                   report("receive: " + ec.message());
                                 else
                                   on_datagram(bytes);
                                 receive();
                               });
  }

  void on_datagram(std::size_t bytes) {
    ++packets_;
    set_connected(true);
    const mvn::Rejection rejection = mvn::decode_datagram({buffer_.data(), bytes}, *datagram_);
    if (rejection != mvn::Rejection::none)
      return reject("datagram of " + std::to_string(bytes) + " bytes", to_string(rejection));
    if (datagram_->header.character != 0) {
      ++other_characters_;
      return;
    }
    const auto outcome = assembler_.add(*datagram_);
    lost_.store(assembler_.lost());
    late_.store(assembler_.late());
    duplicates_.store(assembler_.duplicates());
    incomplete_.store(assembler_.incomplete());
    if (outcome == mvn::SampleAssembler::Outcome::oversized)
      return reject(sample_name(), "more than " + std::to_string(mvn::kMaxSampleItems) + " items");
    if (outcome == mvn::SampleAssembler::Outcome::complete) on_sample();
  }

  /// A complete sample: handed over if it is a pose of every segment the mapping drives.
  void on_sample() {
    const auto items = assembler_.items();
    if (const std::string problem = mvn::segment_id_problem(items, max_segment_id_);
        !problem.empty())
      return reject(sample_name(), problem);
    begin_pose();
    for (const mvn::PoseItem& item : items)
      set_segment(item.segment, item.position.data(), item.orientation.data());
    if (const std::string missing = missing_segment(); !missing.empty())
      return reject(sample_name(),
                    missing + " among its " + std::to_string(items.size()) + " segments");
    note_frame_sender(sender_);
    hand_over();
  }

  [[nodiscard]] std::string sample_name() const {
    return "sample " + std::to_string(datagram_->header.sample);
  }

  void reject(const std::string& what, std::string_view why) {
    ++rejected_;
    report(what + " from " + sender_.address().to_string() + " rejected: " + std::string(why));
  }

  udp::socket socket_;
  udp::endpoint sender_;
  std::array<std::uint8_t, detail::kMaxDatagram> buffer_{};
  std::unique_ptr<mvn::Datagram> datagram_ = std::make_unique<mvn::Datagram>();
  mvn::SampleAssembler assembler_;
  const std::int32_t max_segment_id_;
};

}  // namespace

std::unique_ptr<NetworkReceiver> make_mvn_receiver(Skeleton skeleton, MvnMapping mapping,
                                                   const ReceiverOptions& options) {
  return std::make_unique<NetworkReceiver>(
      std::make_unique<MvnReceiver>(std::move(skeleton), mapping, options));
}

}  // namespace mocapseg::drivers
