#include "mocapseg/sinks/osc.hpp"

#include <atomic>
#include <cstring>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <nlohmann/json.hpp>

namespace mocapseg::sinks {
namespace {

void append_padded_string(std::vector<std::uint8_t>& out, std::string_view text) {
  out.insert(out.end(), text.begin(), text.end());
  // At least one NUL terminates; more pad to the next multiple of 4 (OSC 1.0, "OSC-string").
  do {
    out.push_back(0);
  } while (out.size() % 4 != 0);
}

void append_big_endian(std::vector<std::uint8_t>& out, std::uint32_t value) {
  out.push_back(static_cast<std::uint8_t>(value >> 24));
  out.push_back(static_cast<std::uint8_t>(value >> 16));
  out.push_back(static_cast<std::uint8_t>(value >> 8));
  out.push_back(static_cast<std::uint8_t>(value));
}

struct TagOf {
  char operator()(std::int32_t) const { return 'i'; }
  char operator()(float) const { return 'f'; }
  char operator()(const std::string&) const { return 's'; }
};

/// An integer field of an event line; frames and ids fit int32 (2^31 frames is 200 days at 120 Hz).
std::int32_t int_field(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer()) return 0;
  return static_cast<std::int32_t>(it->get<std::int64_t>());
}

}  // namespace

std::vector<std::uint8_t> osc_message(std::string_view address,
                                      std::span<const OscArgument> arguments) {
  std::vector<std::uint8_t> out;
  append_padded_string(out, address);
  std::string tags = ",";
  for (const OscArgument& a : arguments) tags += std::visit(TagOf{}, a);
  append_padded_string(out, tags);
  for (const OscArgument& a : arguments) {
    if (const auto* i = std::get_if<std::int32_t>(&a)) {
      append_big_endian(out, static_cast<std::uint32_t>(*i));  // two's complement, as OSC says
    } else if (const auto* f = std::get_if<float>(&a)) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, f, sizeof bits);
      append_big_endian(out, bits);
    } else {
      append_padded_string(out, std::get<std::string>(a));
    }
  }
  return out;
}

std::vector<std::uint8_t> osc_message_for_line(const std::string& line) {
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("type") || !j["type"].is_string())
    return {};
  const std::string type = j["type"].get<std::string>();
  if (type == "end") return osc_message("/mocapseg/end", int_field(j, "frames"));
  return osc_message("/mocapseg/boundary", type, int_field(j, "id"), int_field(j, "frame"),
                     int_field(j, "emitted_at"));
}

struct OscSink::Impl {
  boost::asio::io_context io;  // never run: sends are synchronous on the sink thread
  boost::asio::ip::udp::socket socket{io};
  boost::asio::ip::udp::endpoint target;
  std::atomic<std::uint64_t> sent{0};
};

OscSink::OscSink(const std::string& host, std::uint16_t port) : impl_(std::make_unique<Impl>()) {
  const std::string address = host + ":" + std::to_string(port);
  try {
    boost::asio::ip::udp::resolver resolver(impl_->io);
    impl_->target = resolver.resolve(host, std::to_string(port)).begin()->endpoint();
    impl_->socket.open(impl_->target.protocol());
    impl_->socket.non_blocking(true);
  } catch (const boost::system::system_error& e) {
    throw boost::system::system_error(e.code(), "OSC to " + address);
  }
}

OscSink::~OscSink() = default;

void OscSink::deliver(const EventPtr& event) noexcept {
  try {
    const std::vector<std::uint8_t> message = osc_message_for_line(event->line);
    if (message.empty()) return;
    boost::system::error_code ec;
    impl_->socket.send_to(boost::asio::buffer(message), impl_->target, 0, ec);
    if (!ec) impl_->sent.fetch_add(1);
  } catch (...) {  // bad_alloc: this datagram is lost, as a full send buffer loses one
  }
}

std::uint64_t OscSink::sent() const { return impl_->sent.load(); }

}  // namespace mocapseg::sinks
