// `mocapseg replay`, `mocapseg live` and `mocapseg latency`: a recorded take or a live capture
// system as a frame source through the runtime (driver thread -> SPSC ring -> segmenter thread ->
// event fan-out -> sinks). replay and live share their outputs (OutputOptions, EventSinks) and
// their take handling (Takes).
#include "live_commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string_view>
#include <thread>

#include "mocapseg/drivers/natnet_protocol.hpp"
#include "mocapseg/drivers/network_receiver.hpp"
#include "mocapseg/drivers/take_trigger.hpp"
#include "mocapseg/drivers/usb_devices.hpp"
#include "mocapseg/drivers/usb_source.hpp"
#include "mocapseg/percentile.hpp"
#include "mocapseg/replay/replay_driver.hpp"
#include "mocapseg/report.hpp"
#include "mocapseg/runtime/live_session.hpp"
#include "mocapseg/sinks/event_log.hpp"
#include "mocapseg/sinks/fanout.hpp"
#include "mocapseg/sinks/live_clips.hpp"
#include "mocapseg/sinks/osc.hpp"
#include "mocapseg/sinks/sidecar.hpp"
#include "mocapseg/sinks/tcp_server.hpp"
#include "mocapseg/sinks/view_server.hpp"
#include "options.hpp"
#include "takes.hpp"

namespace mocapseg::cli {

namespace {

std::atomic<bool> g_interrupted{false};

void on_interrupt(int) { g_interrupted.store(true); }

struct Endpoint {
  std::string host;
  std::uint16_t port = 0;
};

/// "HOST:PORT" or "PORT" (host 127.0.0.1: never listen beyond this machine unless asked); the
/// port is the whole rest of the text, 0 .. 65535.
Endpoint parse_endpoint(const std::string& text, const std::string& flag) {
  const auto colon = text.rfind(':');
  const std::string host = colon == std::string::npos ? "127.0.0.1" : text.substr(0, colon);
  const std::string_view port =
      colon == std::string::npos ? text : std::string_view(text).substr(colon + 1);
  std::uint16_t value = 0;
  const auto [end, error] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (error != std::errc() || end != port.data() + port.size())
    throw CLI::ValidationError(flag, "expected HOST:PORT, PORT 0 .. 65535, got '" + text + "'");
  return {host.empty() ? "127.0.0.1" : host, value};
}

/// Runs `open`, which binds or resolves the address `flag` gave: its error names the flag (the
/// sinks' and drivers' errors name the address).
template <class Open>
auto open_for(const std::string& flag, Open open) {
  try {
    return open();
  } catch (const std::exception& e) {
    throw std::runtime_error(flag + ": " + e.what());
  }
}

/// `auto` means block for a lossless source (a file replayed as fast as possible: losing frames
/// there would only make the result depend on the machine's speed), drop-oldest otherwise.
OverflowPolicy overflow_policy(const std::string& overflow, bool lossless_source) {
  if (overflow == "block" || (overflow == "auto" && lossless_source)) return OverflowPolicy::block;
  return overflow == "drop-newest" ? OverflowPolicy::drop_newest : OverflowPolicy::drop_oldest;
}

/// Source options shared by replay and latency: the take and its pacing.
struct SourceOptions {
  TakeOptions take;  // its --frames is not used: --from and --to choose the frames
  std::string speed = "1";
  bool loop = false;
  int from = 0, to = -1;

  void add_to(CLI::App& c) {
    add_take_files(c, take);
    c.add_option("--speed", speed, "times real time, " + replay::speed_range() + ", or 'max'")
        ->capture_default_str();
    c.add_flag("--loop", loop,
               "start again at --from after --to, until interrupted: the segmenter sees the "
               "passes as one long take (a soak test of a long session)");
    c.add_option("--from", from, "first frame, 0-based")->check(kNonNegative);
    c.add_option("--to", to, "last frame, inclusive (-1 = the last)");
  }

  /// --speed as ReplayOptions::speed ('max': 0, unpaced); the whole text must be the number.
  [[nodiscard]] double speed_factor() const {
    if (speed == "max") return 0;
    double factor = 0;
    const char* end = speed.data() + speed.size();
    const auto [last, error] = std::from_chars(speed.data(), end, factor);
    if (error != std::errc() || last != end ||
        !(factor >= replay::kMinSpeed && factor <= replay::kMaxSpeed))
      throw CLI::ValidationError(
          "--speed",
          "expected times real time, " + replay::speed_range() + ", or 'max', got '" + speed + "'");
    return factor;
  }

  [[nodiscard]] replay::ReplayOptions replay_options() const {
    replay::ReplayOptions options;
    options.speed = speed_factor();
    options.loop = loop;
    options.from = from;
    options.to = to;
    return options;
  }

  /// The take's driver, at the take's rate (replay::read_take: the reader its flag names).
  [[nodiscard]] replay::ReplayDriver open() const {
    take.require();
    return replay::ReplayDriver(replay::read_take(take), replay_options());
  }

  [[nodiscard]] std::string name() const { return take.name(); }

  [[nodiscard]] OverflowPolicy overflow_policy(const std::string& overflow) const {
    return cli::overflow_policy(overflow, speed == "max");
  }
};

nlohmann::json distribution_us(const std::vector<double>& seconds) {
  std::vector<double> us;
  us.reserve(seconds.size());
  for (double s : seconds) us.push_back(s * 1e6);
  return {{"count", us.size()},
          {"p50_us", percentile(us, 0.5)},
          {"p99_us", percentile(us, 0.99)},
          {"p999_us", percentile(us, 0.999)},
          {"max_us", us.empty() ? 0.0 : *std::max_element(us.begin(), us.end())}};
}

/// Waits for a source to end by itself, or stops it on Ctrl-C, after `seconds` (0: no limit) or
/// when `should_stop` says so; a terminal gets a progress line.
void wait_for(FrameSource& driver, const std::string& label, double seconds = 0,
              const std::function<bool()>& should_stop = {}) {
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration_cast<
      std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
  while (driver.status().running) {
    if (g_interrupted.load() || (seconds > 0 && std::chrono::steady_clock::now() >= deadline) ||
        (should_stop && should_stop()))
      driver.stop();
    if (terminal)
      std::fprintf(stderr, "\r%s: %lld frames", label.c_str(),
                   static_cast<long long>(driver.status().frames));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (terminal) std::fprintf(stderr, "\n");
  driver.wait();
}

/// A file source that reports a problem has failed (it cannot lose a frame and go on).
void throw_if_failed(const FrameSource& driver, const std::string& label) {
  if (const std::string error = driver.status().last_error; !error.empty())
    throw std::runtime_error(label + " failed: " + error);
}

/// Where events go, shared by replay and live.
struct OutputOptions {
  std::string serve, osc, events, out, clips, view;
  double view_linger = -1;  ///< seconds the view stays up after the input ends; < 0: until Ctrl-C
  bool quiet = false;
  std::size_t ring = 1024;
  std::string overflow = "auto";
  double fps = kCmuFps;  ///< the source's capture rate, for the sessions and the sidecars

  void add_to(CLI::App& c) {
    c.add_option("--serve", serve, "TCP event server HOST:PORT (JSON Lines; 'since <seq>')");
    c.add_option("--osc", osc, "send OSC 1.0 messages over UDP to HOST:PORT");
    c.add_option("--events", events, "append every event to this log file");
    c.add_option("--out", out, "write <take>.segments.json/.csv here when the take ends");
    add_clips_option(c, clips);
    c.add_option("--ring", ring, "frames the driver-to-segmenter ring holds (power of two)")
        ->check(kPowerOfTwo)->capture_default_str();
    c.add_option("--overflow", overflow,
                 "full ring: drop-oldest (live), block (lossless), drop-newest; auto = block at "
                 "replay --speed max, drop-oldest otherwise")
        ->check(CLI::IsMember({"auto", "drop-oldest", "block", "drop-newest"}))
        ->capture_default_str();
    c.add_flag("--quiet", quiet, "no JSON Lines on stdout");
    c.add_option("--view", view, "serve the live view, a web page, on HOST:PORT (port 0: any)");
    c.add_option("--view-linger", view_linger,
                 "with --view: keep serving the result this many seconds after the input ends "
                 "(default: until Ctrl-C)");
  }
};

/// The event fan-out and the sinks OutputOptions choose, shared by replay and live. The --events
/// log is opened before the fan-out is made: a process appending to a log continues its seq
/// numbering (FanoutOptions::first_seq), so that `since <seq>` never takes an old line for a new.
class EventSinks {
 public:
  explicit EventSinks(const OutputOptions& options)
      : log_(options.events.empty() ? nullptr
                                    : std::make_shared<sinks::EventLogSink>(options.events)),
        fanout_({.first_seq = log_ ? log_->last_seq() + 1 : 1}) {
    if (!options.quiet) fanout_.add_sink(std::make_shared<sinks::JsonLinesSink>(std::cout));
    if (log_) fanout_.add_sink(log_);
    if (!options.serve.empty()) add_server(parse_endpoint(options.serve, "--serve"));
    if (!options.osc.empty()) {
      const Endpoint at = parse_endpoint(options.osc, "--osc");
      fanout_.add_sink(
          open_for("--osc", [&] { return std::make_shared<sinks::OscSink>(at.host, at.port); }));
    }
    if (!options.view.empty()) add_view(parse_endpoint(options.view, "--view"), options.fps);
  }

  [[nodiscard]] sinks::EventFanout& fanout() { return fanout_; }
  /// The live view (--view; else null), which the sessions feed frames too.
  [[nodiscard]] const std::shared_ptr<sinks::ViewServer>& view() const { return view_; }

 private:
  void add_server(const Endpoint& at) {
    auto server = open_for(
        "--serve", [&] { return std::make_shared<sinks::TcpEventServer>(at.host, at.port, log_); });
    std::cerr << "mocapseg: serving events on " << at.host << ':' << server->port() << '\n';
    fanout_.add_sink(server);
  }

  void add_view(const Endpoint& at, double fps) {
    sinks::ViewServerOptions view_options;
    view_options.fps = fps;
    view_ = open_for("--view", [&] {
      return std::make_shared<sinks::ViewServer>(at.host, at.port, view_options);
    });
    std::cerr << "mocapseg: live view on http://" << at.host << ':' << view_->port() << "/\n";
    fanout_.add_sink(view_);
  }

  std::shared_ptr<sinks::EventLogSink> log_;  // first: the fan-out's first seq comes from it
  sinks::EventFanout fanout_;
  std::shared_ptr<sinks::ViewServer> view_;
};

/// After the input ends the live view stays up, so the operator can read the result: until
/// Ctrl-C, or for --view-linger seconds. A Ctrl-C that stopped the input ends it too.
void linger(const sinks::ViewServer* view, double seconds) {
  if (view == nullptr) return;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::max(seconds, 0.0)));
  if (g_interrupted.load() || seconds == 0) return;
  if (seconds < 0)
    std::cerr << "mocapseg: the live view stays up until Ctrl-C\n";
  else
    std::cerr << "mocapseg: the live view stays up for " << seconds << " s\n";
  while (!g_interrupted.load() && (seconds < 0 || std::chrono::steady_clock::now() < deadline))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

/// One take after another from one source, each its own LiveSession publishing to one fanout.
/// A frame goes to the take open when it arrives; with none open it is not recorded. begin() and
/// end() may come from another thread than the frames (a take trigger's).
class Takes {
 public:
  /// `clip_format` writes the take's clips (--clips): AMC of its ASF skeleton, or BVH.
  Takes(const Skeleton& skeleton, runtime::SessionOptions options, sinks::EventFanout& fanout,
        const OutputOptions& outputs, sinks::ClipFormat clip_format)
      : options_(std::move(options)),
        fanout_(fanout),
        outputs_(outputs),
        skeleton_(skeleton),
        clip_format_(std::move(clip_format)) {
    // A take trigger may begin the first take long after the command started: stream
    // parameters no take could begin with fail now, as they do without one.
    check_stream_settings(options_.stream, outputs_.fps);
  }

  /// Throws std::invalid_argument for stream parameters no take at `fps` could begin with.
  static void check_stream_settings(const StreamParams& stream, double fps) {
    (void)StreamingSegmenter(at_frame_rate(stream, fps));
  }
  ~Takes() {
    try {
      end();
    } catch (const std::exception& e) {
      std::cerr << "mocapseg: " << e.what() << '\n';
    }
  }
  Takes(const Takes&) = delete;
  Takes& operator=(const Takes&) = delete;

  /// Ends the open take, if any, and opens `name`.
  void begin(const std::string& name) {
    end();
    runtime::SessionOptions options = options_;
    options.take = name;
    options.fps = outputs_.fps;
    if (!outputs_.clips.empty())
      options.clips = std::make_shared<sinks::LiveClips>(outputs_.clips, name, clip_format_);
    if (!outputs_.out.empty())
      options.before_end = [this, name](const std::vector<Interval>& segments) {
        attempt([&] {
          sinks::write_sidecars(outputs_.out, name, outputs_.fps, segments,
                                to_json(options_.stream));
        });
      };
    auto session = std::make_unique<runtime::LiveSession>(skeleton_, options, fanout_);
    std::lock_guard lock(mutex_);
    session_ = std::move(session);
    clips_ = options.clips;
    name_ = name;
    started_ = std::chrono::steady_clock::now();
    std::cerr << "mocapseg: take " << name << " started\n";
  }

  /// Finishes the open take: its last events, its clips (--clips: written as the take went, the
  /// final ones before its end event) and sidecars (--out: before its end event too, by the
  /// session's before_end) and a summary on stderr.
  void end() {
    std::unique_ptr<runtime::LiveSession> session;
    std::shared_ptr<sinks::LiveClips> clips;
    {
      std::lock_guard lock(mutex_);
      session = std::move(session_);
      clips = std::move(clips_);
    }
    if (!session) return;
    session->finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    if (clips)
      attempt([&] {
        clips->flush();
        std::cerr << "mocapseg: " << name_ << ": " << session->segments().size()
                  << " clips in " << outputs_.clips << " (" << clips->files_written()
                  << " files written as the take went, rewrites included)\n";
      });
    const runtime::SessionStats stats = session->stats();
    std::cerr << "mocapseg: " << name_ << ": " << stats.frames_processed << " frames in "
              << seconds << " s, " << stats.frames_dropped << " dropped, "
              << stats.events_published << " events\n";
    if (stats.frames_repaired > 0)
      std::cerr << "mocapseg: " << name_ << ": " << stats.frames_repaired
                << " frames had non-finite values; each such value held the channel's last "
                   "finite one\n";
    report_clipped_refinements(std::cerr, name_, stats.refinements_clipped,
                               options_.stream.history);
  }

  void on_frame(const Frame& frame) noexcept {
    std::lock_guard lock(mutex_);
    if (session_) session_->on_frame(frame);
  }

  /// Throws when some take's sidecars or clips could not be written (each failure was reported
  /// when it happened), so that the command ends with an error status.
  void throw_if_outputs_failed() const {
    if (outputs_failed_.load())
      throw std::runtime_error("some take's files could not be written (see above)");
  }

 private:
  /// Writes one of a take's files. A failure is reported and remembered, not thrown: the take's
  /// events still go out, its other files and the takes after it still get written (it runs on
  /// the segmenter thread for the sidecars, and end() may run on a take trigger's thread).
  template <typename Write>
  void attempt(Write write) noexcept {
    try {
      write();
    } catch (const std::exception& e) {
      std::cerr << "mocapseg: " << name_ << ": " << e.what() << '\n';
      outputs_failed_.store(true);
    }
  }

  const runtime::SessionOptions options_;
  sinks::EventFanout& fanout_;
  const OutputOptions& outputs_;
  const Skeleton& skeleton_;
  const sinks::ClipFormat clip_format_;
  std::mutex mutex_;  // guards session_ between the frame thread and begin()/end()
  std::unique_ptr<runtime::LiveSession> session_;
  std::shared_ptr<sinks::LiveClips> clips_;  // the open take's (--clips)
  std::string name_;
  std::chrono::steady_clock::time_point started_;
  std::atomic<bool> outputs_failed_{false};
};

struct ReplayCommand {
  SourceOptions source;
  SegmenterOptions segmenter;
  StreamParams stream;
  OutputOptions outputs;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "replay", "play a take at its capture rate through the live runtime; events as they happen");
    source.add_to(*c);
    segmenter.add_to(*c);
    add_stream_options(*c, stream);
    outputs.add_to(*c);
    c->callback([this] { run(); });
  }

  void run() {
    std::signal(SIGINT, on_interrupt);
    replay::ReplayDriver driver = source.open();
    report_warnings(driver.motion());
    stream.segmenter = segmenter.params();
    outputs.fps = driver.options().fps;  // the driver's: --fps, a BVH's own, or 120
    EventSinks events(outputs);
    {
      Takes takes(driver.skeleton(),
                  {stream, outputs.ring, source.overflow_policy(outputs.overflow), "",
                   events.view()},
                  events.fanout(), outputs, clip_format(driver.skeleton(), driver.bvh_layout()));
      takes.begin(source.name());
      driver.start([&](const Frame& frame) { takes.on_frame(frame); });
      wait_for(driver, "replay " + source.name());
      throw_if_failed(driver, "replay " + source.name());
      takes.end();
      takes.throw_if_outputs_failed();
    }
    events.fanout().stop();
    linger(events.view().get(), outputs.view_linger);
  }
};

/// When a live take ends by itself, whatever the source: after a number of frames, or when none
/// came for a while after the first (the sender has stopped).
class EndRules {
 public:
  EndRules(std::int64_t max_frames, double idle_seconds)
      : max_frames_(max_frames), idle_seconds_(idle_seconds) {}

  /// The source's thread, per frame: whether to hand the frame on. At the limit it asks the
  /// source to stop; frames the source still delivers after that are not handed on.
  bool admit(FrameSource& source) noexcept {
    last_frame_.store(steady_seconds(), std::memory_order_relaxed);
    if (max_frames_ <= 0) return true;
    const std::int64_t seen = ++seen_;
    if (seen == max_frames_) source.stop();
    return seen <= max_frames_;
  }
  /// Any thread: no frame for idle_seconds since the last one.
  [[nodiscard]] bool idle() const noexcept {
    return idle_seconds_ > 0 && quiet_seconds() > idle_seconds_;
  }
  /// Any thread: seconds since the last frame; 0 before the first.
  [[nodiscard]] double quiet_seconds() const noexcept {
    const double last = last_frame_.load(std::memory_order_relaxed);
    return last > 0 ? steady_seconds() - last : 0;
  }

 private:
  std::int64_t max_frames_;
  double idle_seconds_;
  std::int64_t seen_ = 0;  // the source's thread only
  std::atomic<double> last_frame_{0};
};

/// Says once, on stderr, when a live source's frames come at another rate than --fps: every
/// window is scaled to --fps, so it would last other durations than the documented ones.
class SourceRateCheck {
 public:
  explicit SourceRateCheck(double fps) : fps_(fps) {}

  /// The source's thread, per frame: its number and handover time (steady seconds). Measures
  /// frame numbers per second over 2 s, from the 10th frame: the first ones may wait for the
  /// receiver to start.
  void on_frame(const Frame& frame) noexcept {
    if (done_ || ++seen_ < kSkippedFrames) return;
    if (first_number_ < 0) {
      first_number_ = frame.number;
      first_seconds_ = frame.timestamp;
      return;
    }
    const double seconds = frame.timestamp - first_seconds_;
    if (seconds < kMeasureSeconds) return;
    done_ = true;
    const double measured = (frame.number - first_number_) / seconds;
    if (std::abs(measured / fps_ - 1) > kTolerance)
      std::fprintf(stderr,
                   "mocapseg: live: the source streams about %.0f frames/s, --fps is %g: every "
                   "window lasts %.2f times its documented duration; give --fps %.0f\n",
                   measured, fps_, fps_ / measured, measured);
  }

 private:
  static constexpr int kSkippedFrames = 10;
  static constexpr double kMeasureSeconds = 2.0;
  static constexpr double kTolerance = 0.1;  // 120 against 100 or 144 Hz; not network jitter
  double fps_;
  bool done_ = false;
  int seen_ = 0;
  int first_number_ = -1;
  double first_seconds_ = 0;
};

/// `mocapseg live`: frames from a capture system instead of a file.
struct LiveCommand {
  std::string usb, serial, mvn, natnet, asf, trigger;
  drivers::UsbSourceOptions usb_options;
  double reconnect_min = 0.1, reconnect_max = 5;
  std::string mapping = "mvn";
  std::string take = "live";
  std::int64_t frames = 0;
  double duration = 0, idle = 0;
  SegmenterOptions segmenter;
  StreamParams stream;
  OutputOptions outputs;
  // The source when it is MVN or NatNet (null for USB): messages name its peer.
  const drivers::NetworkReceiver* network_receiver = nullptr;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "live", "segment a live capture (a USB device, an Xsens MVN or OptiTrack NatNet "
                "stream); events as they happen, the same outputs as replay");
    CLI::Option* usb_option = c->add_option(
        "--usb", usb, "open the USB capture device VID:PID (hexadecimal; docs/usb-protocol.md)");
    CLI::Option* mvn_option =
        c->add_option("--mvn", mvn, "listen for Xsens MVN network streaming on HOST:PORT");
    CLI::Option* natnet_option = c->add_option(
        "--natnet", natnet, "connect to the NatNet server (Motive) at HOST[:command port 1510]");
    for (CLI::Option* one : {usb_option, mvn_option, natnet_option})
      for (CLI::Option* other : {usb_option, mvn_option, natnet_option})
        if (one != other) one->excludes(other);
    add_usb_options(*c);
    c->add_option("--asf", asf, "the actor's ASF skeleton the stream is mapped onto")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("--mapping", mapping,
                  "MVN segments: 'mvn' (MVN's 23 segments) or 'skeleton' (segment k+1 = ASF bone "
                  "k)")
        ->check(CLI::IsMember({"mvn", "skeleton"}))
        ->capture_default_str();
    c->add_option("--trigger", trigger,
                  "listen for CaptureStart/CaptureStop XML on [HOST:]PORT; takes follow them");
    c->add_option("--take", take, "take name without --trigger")->capture_default_str();
    c->add_option("--frames", frames, "stop after this many frames")->check(kNonNegative);
    c->add_option("--duration", duration, "stop after this many seconds")
        ->check(kNonNegative);
    c->add_option("--idle", idle, "stop when no frame came for this many seconds (after the first)")
        ->check(kNonNegative);
    segmenter.add_to(*c);
    add_stream_options(*c, stream);
    outputs.add_to(*c);
    c->add_option("--fps", outputs.fps,
                  "the source's capture rate: the sidecars' fps, and the rate frame-count "
                  "parameters (120-fps frames) are scaled to")
        ->capture_default_str();
    c->callback([this] { run(); });
  }

  void add_usb_options(CLI::App& c) {
    c.add_option("--serial", serial, "with --usb: the device with this serial number")
        ->needs("--usb");
    c.add_option("--usb-interface", usb_options.interface_number, "with --usb: interface to claim")
        ->check(CLI::Range(0, 255))->capture_default_str();
    c.add_option("--usb-endpoint", usb_options.endpoint,
                 "with --usb: IN endpoint address, e.g. 0x81 (0: the interface's first IN)")
        ->check(CLI::Range(0, 255))->capture_default_str();
    c.add_option("--usb-transfers", usb_options.transfers,
                 "with --usb: asynchronous transfers kept in flight")
        ->check(CLI::Range(1, 64))->capture_default_str();
    c.add_option("--usb-transfer-bytes", usb_options.transfer_bytes,
                 "with --usb: bytes per transfer (0: one packet, rounded up to the endpoint's)")
        ->check(kNonNegative)->capture_default_str();
    c.add_option("--reconnect-min", reconnect_min,
                 "with --usb: seconds before the first retry after an unplug or a failure")
        ->check(kPositive)->capture_default_str();
    c.add_option("--reconnect-max", reconnect_max,
                 "with --usb: the retry interval doubles up to this many seconds")
        ->check(kPositive)->capture_default_str();
  }

  /// The one place a live source is chosen.
  [[nodiscard]] std::unique_ptr<FrameSource> open(const Skeleton& skeleton) {
    if (!usb.empty()) {
      try {
        usb_options.id = drivers::parse_usb_id(usb);
      } catch (const std::invalid_argument& e) {
        throw CLI::ValidationError("--usb", e.what());
      }
      usb_options.serial = serial;
      usb_options.reconnect_min = milliseconds(reconnect_min);
      usb_options.reconnect_max = std::max(usb_options.reconnect_min, milliseconds(reconnect_max));
      std::cerr << "mocapseg: opening USB device " << usb << " (waits for it if absent)\n";
      return std::make_unique<drivers::UsbFrameSource>(skeleton, usb_options);
    }
    drivers::ReceiverOptions options;
    if (!mvn.empty()) {
      const Endpoint at = parse_endpoint(mvn, "--mvn");
      options.host = at.host;
      options.port = at.port;
      auto receiver = open_for("--mvn", [&] {
        return drivers::make_mvn_receiver(
            skeleton, mapping == "mvn" ? drivers::MvnMapping::mvn : drivers::MvnMapping::skeleton,
            options);
      });
      std::cerr << "mocapseg: listening for MVN on " << at.host << ':' << receiver->local_port()
                << '\n';
      network_receiver = receiver.get();
      return receiver;
    }
    if (!natnet.empty()) {
      const bool has_port = natnet.find(':') != std::string::npos;
      const Endpoint at = has_port ? parse_endpoint(natnet, "--natnet")
                                   : Endpoint{natnet, drivers::natnet::kDefaultCommandPort};
      options.host = at.host;
      options.port = at.port;
      std::cerr << "mocapseg: connecting to NatNet server " << at.host << ':' << at.port << '\n';
      auto receiver =
          open_for("--natnet", [&] { return drivers::make_natnet_receiver(skeleton, options); });
      network_receiver = receiver.get();
      return receiver;
    }
    throw CLI::ValidationError("live", "give --usb VID:PID, --mvn HOST:PORT or --natnet HOST[:PORT]");
  }

  static std::chrono::milliseconds milliseconds(double seconds) {
    return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0 + 0.5));
  }

  void run() {
    std::signal(SIGINT, on_interrupt);
    const Skeleton skeleton = read_asf(asf);
    stream.segmenter = segmenter.params();
    Takes::check_stream_settings(stream, outputs.fps);  // before the source is opened
    auto source = open(skeleton);
    EventSinks events(outputs);
    {
      Takes takes(source->skeleton(),
                  {stream, outputs.ring, overflow_policy(outputs.overflow, false), "",
                   events.view()},
                  events.fanout(), outputs, sinks::amc_clips(source->skeleton()));
      std::unique_ptr<drivers::TriggerListener> listener;
      if (trigger.empty()) {
        takes.begin(take);
      } else {
        const Endpoint at = parse_endpoint(trigger, "--trigger");
        listener = open_for("--trigger", [&] {
          return std::make_unique<drivers::TriggerListener>(
              at.host, at.port, [&takes](const drivers::TakeTrigger& t) { follow(takes, t); });
        });
        std::cerr << "mocapseg: take triggers on " << at.host << ':' << listener->port() << '\n';
      }
      EndRules end_rules(frames, idle);
      SourceRateCheck rate_check(outputs.fps);
      source->start([&](const Frame& frame) {
        rate_check.on_frame(frame);
        if (end_rules.admit(*source)) takes.on_frame(frame);
      });
      wait_for(*source, "live", duration, [&end_rules] { return end_rules.idle(); });
      if (end_rules.idle()) say_quiet(end_rules.quiet_seconds());
      if (listener) listener->stop();
      takes.end();
      report(*source);
      takes.throw_if_outputs_failed();
      if (listener && !listener->last_error().empty())
        throw std::runtime_error(listener->last_error());
      throw_if_nothing_captured(*source);
    }
    events.fanout().stop();
    linger(events.view().get(), outputs.view_linger);
  }

  /// Begins or ends a take as a trigger says. A take that cannot begin is named on stderr at
  /// once, and thrown on: the listener keeps it (last_error), which fails the command at its end.
  static void follow(Takes& takes, const drivers::TakeTrigger& trigger) {
    if (trigger.kind == drivers::TakeTrigger::Kind::stop) {
      takes.end();
      return;
    }
    const std::string name = triggered_take_name(trigger);
    try {
      takes.begin(name);
    } catch (const std::exception& e) {
      const std::string failure = "take " + name + " did not start: " + e.what();
      std::cerr << "mocapseg: " << failure << '\n';
      throw std::runtime_error(failure);
    }
  }

  /// A triggered take goes by its name made a file name (sinks::take_file_name): its files are
  /// named after it inside --out and --clips, and a name from the network must not write outside
  /// them. Renamed rather than refused: a studio would rather find take "a/b" filed as "a_b" than
  /// lose it mid-shoot. The operator is told, with the sender.
  static std::string triggered_take_name(const drivers::TakeTrigger& trigger) {
    const std::string name = sinks::take_file_name(trigger.name);
    if (!trigger.name.empty() && name != trigger.name)
      std::cerr << "mocapseg: take trigger from " << trigger.sender << ": '" << trigger.name
                << "' is not a file name; the take is '" << name << "'\n";
    return name;
  }

  /// The source as messages name it: a network source's peer, or the USB device.
  [[nodiscard]] std::string source_name() const {
    return network_receiver != nullptr ? network_receiver->peer() : "USB device " + usb;
  }

  /// The run ends because the source went quiet (--idle, the documented end of a take): whose
  /// frames stopped, and how long ago the last one came.
  void say_quiet(double seconds) const {
    std::fprintf(stderr, "mocapseg: live: %s went quiet: no frame for %.1f s (--idle %g)\n",
                 source_name().c_str(), seconds, idle);
  }

  /// A network source that delivered no frame at all fails the command, saying whom it listened
  /// to or asked and why nothing came: a capture tool that captured nothing has failed. A USB
  /// source waits for its device by design and ends cleanly (README: "With no device").
  void throw_if_nothing_captured(const FrameSource& source) const {
    if (network_receiver != nullptr && source.status().frames == 0)
      throw std::runtime_error("live: nothing captured: " + network_receiver->why_no_frames());
  }

  /// What the source did, and the last problem seen (never fatal for a live source).
  static void report(const FrameSource& source) {
    const SourceStatus status = source.status();
    std::cerr << "mocapseg: live: " << status.frames << " frames, " << status.dropped
              << " dropped; " << source.diagnostics() << '\n';
    if (const std::string error = status.last_error; !error.empty())
      std::cerr << "mocapseg: live: last problem: " << error << '\n';
  }
};

struct LatencyCommand {
  SourceOptions source;
  SegmenterOptions segmenter;
  StreamParams stream;
  int streams = 1;
  std::string report;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand(
        "latency", "replay a take through the runtime (N concurrent streams) and report latency");
    source.add_to(*c);
    segmenter.add_to(*c);
    add_stream_options(*c, stream);
    c->add_option("--streams", streams, "concurrent streams, each its own driver and segmenter")
        ->check(CLI::Range(1, 256))->capture_default_str();
    c->add_option("--report", report, "write the JSON report here (default: stdout)");
    c->callback([this] { run(); });
  }

  void run() {
    std::signal(SIGINT, on_interrupt);
    stream.segmenter = segmenter.params();
    sinks::EventFanout fanout;  // no sinks: measures the runtime, not a terminal
    std::vector<std::unique_ptr<replay::ReplayDriver>> drivers;
    std::vector<std::unique_ptr<runtime::LiveSession>> sessions;
    for (int i = 0; i < streams; ++i) {
      // Built in place: a driver owns a thread and neither copies nor moves.
      drivers.emplace_back(new replay::ReplayDriver(source.open()));
      if (i == 0) report_warnings(drivers.back()->motion());  // every stream plays the same take
      runtime::SessionOptions options{stream, 1024, source.overflow_policy("auto"),
                                      source.name() + "#" + std::to_string(i)};
      options.fps = drivers.back()->options().fps;
      options.keep_latencies = true;
      sessions.push_back(
          std::make_unique<runtime::LiveSession>(drivers.back()->skeleton(), options, fanout));
    }
    const auto started = std::chrono::steady_clock::now();
    for (int i = 0; i < streams; ++i) {
      runtime::LiveSession* session = sessions[static_cast<std::size_t>(i)].get();
      drivers[static_cast<std::size_t>(i)]->start(
          [session](const Frame& frame) { session->on_frame(frame); });
    }
    for (auto& driver : drivers) {
      wait_for(*driver, "latency " + source.name());
      throw_if_failed(*driver, "latency " + source.name());
    }
    for (auto& session : sessions) session->finish();
    fanout.stop();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    write(summarise(drivers, sessions, seconds));
  }

  nlohmann::json summarise(const std::vector<std::unique_ptr<replay::ReplayDriver>>& drivers,
                           const std::vector<std::unique_ptr<runtime::LiveSession>>& sessions,
                           double seconds) const {
    std::vector<double> frame_latency, event_latency, pacing;
    std::uint64_t frames = 0, dropped = 0;
    const runtime::SessionStats first = sessions.front()->stats();
    for (const auto& session : sessions) {
      const auto& f = session->frame_latencies();
      frame_latency.insert(frame_latency.end(), f.begin(), f.end());
      const auto& e = session->event_latencies();
      event_latency.insert(event_latency.end(), e.begin(), e.end());
      frames += session->stats().frames_processed;
      dropped += session->stats().frames_dropped;
    }
    for (const auto& driver : drivers) {
      const auto errors = driver->pacing_errors();
      pacing.insert(pacing.end(), errors.begin(), errors.end());
    }
    return {{"take", source.name()},
            {"speed", source.speed},
            {"streams", streams},
            {"wall_seconds", seconds},
            {"frames", frames},
            {"frames_dropped", dropped},
            // Stream 0: first to last handover (the replay's own duration) and first handover
            // to last frame processed (what --speed max measures: the runtime's throughput).
            {"replay_seconds", first.last_handover - first.first_handover},
            {"processed_seconds", first.last_processed - first.first_handover},
            {"take_seconds",
             static_cast<double>(first.frames_processed) / drivers.front()->options().fps},
            {"frame_latency", distribution_us(frame_latency)},
            {"pacing_error", distribution_us(pacing)},
            {"event_latency", distribution_us(event_latency)},
            {"params", to_json(stream)}};
  }

  void write(const nlohmann::json& result) const {
    if (report.empty()) {
      std::cout << json_text(result, 2) << '\n';
      return;
    }
    std::ofstream file(report);
    file << json_text(result, 2) << '\n';
    if (!file) throw std::runtime_error(report + ": cannot write the latency report");
  }
};

struct DevicesCommand {
  std::string usb;

  void add_to(CLI::App& app) {
    CLI::App* c = app.add_subcommand("devices", "list USB devices libusb sees (capture hardware)");
    c->add_option("--usb", usb, "only devices with this VID:PID (hexadecimal)");
    c->callback([this] { run(); });
  }

  void run() const {
    std::optional<drivers::UsbId> filter;
    if (!usb.empty()) {
      try {
        filter = drivers::parse_usb_id(usb);
      } catch (const std::invalid_argument& e) {
        throw CLI::ValidationError("--usb", e.what());
      }
    }
    const auto devices = drivers::list_usb_devices(filter);
    if (devices.empty()) {
      std::cout << "no USB devices found" << (usb.empty() ? "" : " matching " + usb) << '\n';
      return;
    }
    for (const auto& d : devices) {
      char line[64];
      std::snprintf(line, sizeof line, "%04x:%04x bus %03d device %03d", d.id.vendor,
                    d.id.product, d.bus, d.address);
      std::cout << line << '\n';
    }
  }
};

}  // namespace

void register_live_commands(CLI::App& app) {
  static ReplayCommand replay_command;
  static LiveCommand live_command;
  static LatencyCommand latency_command;
  static DevicesCommand devices_command;
  replay_command.add_to(app);
  live_command.add_to(app);
  latency_command.add_to(app);
  devices_command.add_to(app);
}

}  // namespace mocapseg::cli
