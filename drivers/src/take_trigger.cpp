#include "mocapseg/drivers/take_trigger.hpp"

#include <pthread.h>

#include <array>
#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/udp.hpp>
#include <charconv>
#include <mutex>
#include <thread>

namespace mocapseg::drivers {

namespace {

namespace asio = boost::asio;
using udp = asio::ip::udp;

/// The VALUE attribute of the first <element .../>, quoted with " or '.
std::optional<std::string_view> value_of(std::string_view xml, std::string_view element) {
  const std::string open = "<" + std::string(element);
  std::size_t at = xml.find(open);
  // "<Name" must not match "<NameSpace": the next character ends the tag name.
  while (at != std::string_view::npos && at + open.size() < xml.size() &&
         std::string_view(" \t\r\n/>").find(xml[at + open.size()]) == std::string_view::npos)
    at = xml.find(open, at + 1);
  if (at == std::string_view::npos) return std::nullopt;
  const std::size_t end = xml.find('>', at);
  const std::string_view tag = xml.substr(at, end == std::string_view::npos ? end : end - at);
  const std::size_t key = tag.find("VALUE=");
  if (key == std::string_view::npos || key + 7 > tag.size()) return std::nullopt;
  const char quote = tag[key + 6];
  if (quote != '"' && quote != '\'') return std::nullopt;
  const std::size_t close = tag.find(quote, key + 7);
  if (close == std::string_view::npos) return std::nullopt;
  return tag.substr(key + 7, close - key - 7);
}

}  // namespace

std::optional<TakeTrigger> parse_take_trigger(std::string_view packet) {
  TakeTrigger trigger;
  const std::size_t start = packet.find("<CaptureStart");
  const std::size_t stop = packet.find("<CaptureStop");
  if (start == std::string_view::npos && stop == std::string_view::npos) return std::nullopt;
  trigger.kind = start < stop ? TakeTrigger::Kind::start : TakeTrigger::Kind::stop;
  const std::string_view closing =
      trigger.kind == TakeTrigger::Kind::start ? "</CaptureStart>" : "</CaptureStop>";
  if (packet.find(closing) == std::string_view::npos) return std::nullopt;  // truncated
  if (const auto name = value_of(packet, "Name")) trigger.name = std::string(*name);
  if (const auto id = value_of(packet, "PacketID")) {
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(id->data(), id->data() + id->size(), value);
    if (ec == std::errc() && end == id->data() + id->size()) trigger.packet = value;
  }
  return trigger;
}

namespace detail {

struct TriggerListenerImpl {
  TriggerListenerImpl(const std::string& host, std::uint16_t port,
                      TriggerListener::Callback callback)
      : on_trigger(std::move(callback)),
        peer(name(host, port)),
        guard(asio::make_work_guard(io)),
        socket(io) {
    try {
      const udp::endpoint at(asio::ip::make_address(host), port);
      socket.open(at.protocol());
      socket.set_option(udp::socket::reuse_address(true));  // beside the capture software
      socket.bind(at);
    } catch (const std::exception& e) {
      throw std::runtime_error(peer + ": cannot listen: " + e.what());
    }
    peer = name(host, bound_port());  // port 0: the one bound
    receive();
    thread = std::thread([this] { io.run(); });
    pthread_setname_np(thread.native_handle(), "mocapseg-trigger");
  }

  void receive() {
    socket.async_receive_from(asio::buffer(buffer), sender,
                              [this](const boost::system::error_code& ec, std::size_t bytes) {
                                if (ec == asio::error::operation_aborted) return;
                                if (!ec) on_packet({buffer.data(), bytes});
                                receive();
                              });
  }

  void on_packet(std::string_view packet) {
    auto trigger = parse_take_trigger(packet);
    if (!trigger || (trigger->packet && trigger->packet == last_packet)) {
      ++ignored;
      return;
    }
    last_packet = trigger->packet;
    trigger->sender = sender.address().to_string() + ":" + std::to_string(sender.port());
    try {
      on_trigger(*trigger);
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex);
      last_error = peer + ": trigger from " + trigger->sender + ": " + e.what();
    }
  }

  [[nodiscard]] std::uint16_t bound_port() const { return socket.local_endpoint().port(); }
  static std::string name(const std::string& host, std::uint16_t port) {
    return "take triggers on " + host + ":" + std::to_string(port);
  }

  TriggerListener::Callback on_trigger;
  std::string peer;  ///< "take triggers on HOST:PORT", the port bound, for messages
  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> guard;
  udp::socket socket;
  udp::endpoint sender;
  std::array<char, 65536> buffer{};
  std::optional<std::int64_t> last_packet;
  std::atomic<std::int64_t> ignored{0};
  std::thread thread;
  mutable std::mutex mutex;  // guards last_error
  std::string last_error;
};

}  // namespace detail

TriggerListener::TriggerListener(const std::string& host, std::uint16_t port, Callback on_trigger)
    : impl_(std::make_unique<detail::TriggerListenerImpl>(host, port, std::move(on_trigger))) {}

TriggerListener::~TriggerListener() { stop(); }

void TriggerListener::stop() noexcept {
  impl_->io.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::uint16_t TriggerListener::port() const { return impl_->bound_port(); }
std::int64_t TriggerListener::ignored() const { return impl_->ignored.load(); }
std::string TriggerListener::last_error() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_error;
}

}  // namespace mocapseg::drivers
