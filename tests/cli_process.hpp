// `mocapseg` run as a child process by tests that need it live (a server, a USB device): its
// stdout and stderr go to files the test reads while it runs and after it exits.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace mocapseg::testing {

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline nlohmann::json last_line(const std::string& output) {
  const auto end = output.find_last_not_of('\n');
  if (end == std::string::npos) return {};
  const auto start = output.rfind('\n', end);
  return nlohmann::json::parse(output.substr(start == std::string::npos ? 0 : start + 1, end + 1));
}

/// `mocapseg ARGS` in the background, stdout and stderr into files named after `name` and this
/// process (ctest runs tests as parallel processes that start the same commands).
class Cli {
 public:
  explicit Cli(const std::vector<std::string>& args, const std::string& name)
      : out_(output_path(name, "out")), err_(output_path(name, "err")) {
    // Gone before the child starts: a previous run's lines must not be read as this one's.
    std::filesystem::remove(out_);
    std::filesystem::remove(err_);
    pid_ = fork();
    if (pid_ == 0) {
      const int out = open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      dup2(err, STDERR_FILENO);
      std::vector<char*> argv{const_cast<char*>(MOCAPSEG_CLI)};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(MOCAPSEG_CLI, argv.data());
      _exit(127);
    }
  }
  ~Cli() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::error_code ignored;
    std::filesystem::remove(out_, ignored);
    std::filesystem::remove(err_, ignored);
  }

  /// The first match of `pattern`'s group 1 on stderr, waiting up to `timeout`.
  std::string wait_for_stderr(const std::regex& pattern, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::smatch match;
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = read_file(err_);
      if (std::regex_search(text, match, pattern)) return match[1];
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return {};
  }

  /// Waits for the exit; false if it did not come in time (then it is killed) or was a failure.
  bool wait(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return exit_code_ == 0;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  /// After wait() saw the exit: its status (-1 for a signal); -1 before.
  [[nodiscard]] int exit_code() const { return exit_code_; }
  [[nodiscard]] std::string out() const { return read_file(out_); }
  [[nodiscard]] std::string err() const { return read_file(err_); }

 private:
  static std::filesystem::path output_path(const std::string& name, const char* stream) {
    return std::filesystem::temp_directory_path() /
           ("mocapseg_" + name + "." + std::to_string(getpid()) + "." + stream);
  }

  std::filesystem::path out_, err_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int exit_code_ = -1;
};

}  // namespace mocapseg::testing
