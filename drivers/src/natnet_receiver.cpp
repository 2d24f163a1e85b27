// The NatNet receiver: a client of Motive's command port. NAT_CONNECT is repeated every second
// until NAT_SERVERINFO answers (Motive may start after us); its NatNet version chooses the frame
// layout and its connection info the transport: unicast frames come back to the command socket,
// which sends NAT_KEEPALIVE every second so the server keeps streaming; multicast frames arrive on
// a socket bound to the announced data port that joined the announced group. NAT_REQUEST_MODELDEF
// is repeated until a skeleton description names the bones, and again whenever a frame says the
// tracked models changed. A packet that is no NatNet message is rejected; messages this client
// does not use (responses, echoes) are passed over.
#include <array>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/multicast.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <memory>
#include <optional>

#include "mocapseg/drivers/natnet_protocol.hpp"
#include "mocapseg/drivers/network_receiver.hpp"
#include "receiver_core.hpp"

namespace mocapseg::drivers {

namespace {

using detail::error_code;
using detail::udp;
namespace asio = detail::asio;

constexpr auto kRetryPeriod = std::chrono::seconds(1);
constexpr natnet::Version kClientVersion{4, 1, 0, 0};
// Frame numbers further back than this are a restarted count (Motive looping a take), not late.
constexpr std::int64_t kReorderWindow = 120;
// Frame numbers further ahead than this are a restarted (or corrupt) count, not lost frames: an
// hour at 1000 Hz (capture rates are 30 to a few hundred Hz). No take goes on through an hour
// without a frame, and a corrupt frame number would otherwise report up to 2^32 lost.
constexpr std::int64_t kMaxLostFrames = std::int64_t{1000} * 3600;
constexpr std::int32_t kBoneIdMask = 0xffff;  // a skeleton bone's id: skeleton << 16 | bone

udp::endpoint server_endpoint(const ReceiverOptions& options) {
  error_code ec;
  const auto address = asio::ip::make_address(options.host, ec);
  if (ec) throw std::invalid_argument("NatNet server '" + options.host + "': not an IP address");
  return {address, options.port};
}

class NatNetReceiver final : public detail::ReceiverImpl {
 public:
  NatNetReceiver(Skeleton skeleton, const ReceiverOptions& options)
      : ReceiverImpl(std::move(skeleton), "mocapseg-natnet",
                     "NatNet server " + options.host + ":" + std::to_string(options.port)),
        server_(server_endpoint(options)),
        command_(io_, udp::endpoint(server_.protocol(), 0)),
        data_(io_),
        retry_(io_) {
    detail::enlarge_receive_buffer(command_);  // unicast frames come back to it
  }
  ~NatNetReceiver() override { stop(); }

  [[nodiscard]] std::uint16_t local_port() const override {
    return data_.is_open() ? data_.local_endpoint().port() : command_.local_endpoint().port();
  }

  [[nodiscard]] std::string why_no_frames() const override {
    if (!server_info_) {
      const std::string connects = " (" + std::to_string(connects_sent_) + " NAT_CONNECT sent)";
      const std::int64_t packets = packets_.load();
      if (packets == 0) return "never answered" + connects;
      return std::to_string(packets) + " packets came, none a server info this client can use" +
             connects;
    }
    if (!skeleton_id_) return "answered, but described no skeleton (stream skeletons in Motive)";
    return "described skeleton " + std::to_string(*skeleton_id_) + ", but sent no frame of it";
  }

 private:
  void begin() override {
    receive(command_, command_buffer_, command_sender_);
    tick();
  }

  /// Every second: connect until the server answers, then ask for the models until they name a
  /// skeleton, and keep a unicast stream alive.
  void tick() {
    if (!server_info_) {
      send(natnet::encode_connect("mocapseg", kClientVersion));
      ++connects_sent_;
    } else if (!skeleton_id_) {
      send(natnet::encode_request(natnet::kRequestModelDef));
    }
    if (server_info_ && !server_info_->multicast) send(natnet::encode_request(natnet::kKeepAlive));
    retry_.expires_after(kRetryPeriod);
    retry_.async_wait([this](const error_code& ec) {
      if (!ec) tick();
    });
  }

  void send(const std::vector<std::uint8_t>& packet) {
    error_code ec;
    command_.send_to(asio::buffer(packet), server_, 0, ec);
    if (ec) report("send: " + ec.message());
  }

  void receive(udp::socket& socket, std::vector<std::uint8_t>& buffer, udp::endpoint& sender) {
    socket.async_receive_from(
        asio::buffer(buffer), sender,
        [this, &socket, &buffer, &sender](const error_code& ec, std::size_t bytes) {
          if (ec == asio::error::operation_aborted) return;
          // An ICMP "port unreachable" (no server yet) is reported and
          // the connect retried; never fatal.
          if (ec)
            report("receive: " + ec.message());
          else
            on_packet({buffer.data(), bytes}, sender);
          receive(socket, buffer, sender);
        });
  }

  void on_packet(std::span<const std::uint8_t> packet, const udp::endpoint& sender) {
    ++packets_;
    sender_ = sender;
    if (const auto why = natnet::check_message(packet); why != natnet::Rejection::none)
      return reject("packet", packet, why);
    switch (natnet::message_id(packet)) {
      case natnet::kServerInfo:
        on_server_info(packet);
        break;
      case natnet::kModelDef:
        on_model_definitions(packet);
        break;
      case natnet::kFrameOfData:
        on_frame(packet);
        break;
      default:
        break;  // responses, echoes, other clients' traffic
    }
  }

  void reject(const char* what, std::span<const std::uint8_t> packet, natnet::Rejection why) {
    ++rejected_;
    report(std::string(what) + " of " + std::to_string(packet.size()) + " bytes from " +
           sender_.address().to_string() + " rejected: " + std::string(to_string(why)));
  }

  void on_server_info(std::span<const std::uint8_t> packet) {
    natnet::ServerInfo info;
    if (const auto why = natnet::decode_server_info(packet, info); why != natnet::Rejection::none)
      return reject("server info", packet, why);
    if (info.natnet.major < 3) {
      report("server speaks NatNet " + std::to_string(info.natnet.major) + "." +
             std::to_string(info.natnet.minor) + "; 3.0 or later is needed");
      return;
    }
    if (server_info_) return;  // a repeated answer to a repeated connect
    server_info_ = info;
    set_connected(true);
    if (info.multicast) join(info);
    send(natnet::encode_request(natnet::kRequestModelDef));
  }

  void join(const natnet::ServerInfo& info) {
    const auto group = asio::ip::make_address_v4(info.multicast_group);
    const udp::endpoint at(asio::ip::address_v4::any(), info.data_port);
    data_.open(at.protocol());
    detail::enlarge_receive_buffer(data_);
    data_.set_option(udp::socket::reuse_address(true));  // beside other clients on this host
    data_.bind(at);
    // Joined on the interface that reaches the server (loopback for a local Motive).
    const auto local = command_.local_endpoint().address();
    const auto via = server_.address().is_loopback()            ? asio::ip::address_v4::loopback()
                     : local.is_v4() && !local.is_unspecified() ? local.to_v4()
                                                                : asio::ip::address_v4::any();
    data_.set_option(asio::ip::multicast::join_group(group, via));
    receive(data_, data_buffer_, data_sender_);
  }

  void on_model_definitions(std::span<const std::uint8_t> packet) {
    if (!server_info_) return;
    natnet::ModelDefinitions models;
    const auto why = natnet::decode_model_definitions(packet, server_info_->natnet, models);
    if (why != natnet::Rejection::none) return reject("model definitions", packet, why);
    if (models.skeletons.empty()) {
      report("the server describes no skeleton (stream skeletons in Motive)");
      return;
    }
    const natnet::SkeletonDescription& described = models.skeletons.front();
    std::vector<int> ids;
    std::vector<std::string> names;
    for (const natnet::BoneDescription& bone : described.bones) {
      ids.push_back(bone.id & kBoneIdMask);
      names.push_back(bone.name);
    }
    set_map(SegmentMap::by_name(skeleton(), ids, names));
    skeleton_id_ = described.id;
  }

  void on_frame(std::span<const std::uint8_t> packet) {
    if (!server_info_) return;
    const auto why = natnet::decode_frame(packet, server_info_->natnet, frame_);
    if (why != natnet::Rejection::none) return reject("frame", packet, why);
    if (!count_sequence(frame_.frame)) return;
    if (frame_.models_changed) skeleton_id_.reset();  // tick() asks for the models again
    if (!skeleton_id_) return;
    for (const natnet::SkeletonPose& pose : frame_.skeletons) {
      if (pose.id != *skeleton_id_) continue;
      begin_pose();
      for (std::size_t b = 0; b < pose.bones; ++b) {
        const natnet::RigidBodyPose& bone = frame_.bones[pose.first_bone + b];
        const auto& q = bone.orientation;
        const std::array<float, 4> wxyz{q[3], q[0], q[1], q[2]};
        set_segment(bone.id & kBoneIdMask, bone.position.data(), wxyz.data());
      }
      hand_over();
      return;
    }
  }

  /// Counts gaps, repeats and stragglers in the server's frame numbers; true for a new frame.
  bool count_sequence(std::int32_t frame) {
    if (last_frame_) {
      const std::int64_t step = std::int64_t{frame} - *last_frame_;
      if (step == 0) {
        ++duplicates_;
        return false;
      }
      if (step < 0 && step > -kReorderWindow) {
        ++late_;
        return false;
      }
      // A long way back or ahead: the server restarted its count (or the number is corrupt).
      if (step > 0 && step <= kMaxLostFrames) lost_ += step - 1;
    }
    last_frame_ = frame;
    return true;
  }

  udp::endpoint server_;
  udp::socket command_, data_;
  udp::endpoint command_sender_, data_sender_;
  udp::endpoint sender_;  // of the packet being handled, for messages
  asio::steady_timer retry_;
  std::vector<std::uint8_t> command_buffer_ = std::vector<std::uint8_t>(detail::kMaxDatagram);
  std::vector<std::uint8_t> data_buffer_ = std::vector<std::uint8_t>(detail::kMaxDatagram);
  std::optional<natnet::ServerInfo> server_info_;
  std::optional<std::int32_t> skeleton_id_;
  std::optional<std::int32_t> last_frame_;
  std::int64_t connects_sent_ = 0;  // NAT_CONNECTs sent, for why_no_frames()
  natnet::FrameOfData frame_;
};

}  // namespace

std::unique_ptr<NetworkReceiver> make_natnet_receiver(Skeleton skeleton,
                                                      const ReceiverOptions& options) {
  return std::make_unique<NetworkReceiver>(
      std::make_unique<NatNetReceiver>(std::move(skeleton), options));
}

}  // namespace mocapseg::drivers
