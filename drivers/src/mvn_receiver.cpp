// The Xsens MVN receiver: listens where MVN's network streamer sends (UDP), decodes each datagram,
// reassembles samples and hands over each complete one. Only character 0 is followed (the first
// actor in a multi-person capture).
#include <array>
#include <boost/asio/ip/address.hpp>
#include <memory>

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

class MvnReceiver final : public detail::ReceiverImpl {
 public:
  MvnReceiver(Skeleton skeleton, MvnMapping mapping, const ReceiverOptions& options)
      : ReceiverImpl(std::move(skeleton), "mocapseg-mvn",
                     "MVN " + options.host + ":" + std::to_string(options.port)),
        socket_(io_) {
    set_map(mvn_map(this->skeleton(), mapping));
    try {
      const udp::endpoint at(asio::ip::make_address(options.host), options.port);
      socket_.open(at.protocol());
      detail::enlarge_receive_buffer(socket_);
      socket_.bind(at);
    } catch (const std::exception& e) {
      throw std::runtime_error(peer_ + ": cannot listen: " + e.what());
    }
  }
  ~MvnReceiver() override { stop(); }

  [[nodiscard]] std::uint16_t local_port() const override {
    return socket_.local_endpoint().port();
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
    if (rejection != mvn::Rejection::none) {
      ++rejected_;
      report("datagram of " + std::to_string(bytes) + " bytes from " +
             sender_.address().to_string() + " rejected: " + std::string(to_string(rejection)));
      return;
    }
    if (datagram_->header.character != 0) return;
    const auto outcome = assembler_.add(*datagram_);
    lost_.store(assembler_.lost());
    late_.store(assembler_.late());
    duplicates_.store(assembler_.duplicates());
    if (outcome != mvn::SampleAssembler::Outcome::complete) return;
    begin_pose();
    for (const mvn::PoseItem& item : assembler_.items())
      set_segment(item.segment, item.position.data(), item.orientation.data());
    hand_over();
  }

  udp::socket socket_;
  udp::endpoint sender_;
  std::array<std::uint8_t, detail::kMaxDatagram> buffer_{};
  std::unique_ptr<mvn::Datagram> datagram_ = std::make_unique<mvn::Datagram>();
  mvn::SampleAssembler assembler_;
};

}  // namespace

std::unique_ptr<NetworkReceiver> make_mvn_receiver(Skeleton skeleton, MvnMapping mapping,
                                                   const ReceiverOptions& options) {
  return std::make_unique<NetworkReceiver>(
      std::make_unique<MvnReceiver>(std::move(skeleton), mapping, options));
}

}  // namespace mocapseg::drivers
