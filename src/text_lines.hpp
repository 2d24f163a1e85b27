// Line-by-line tokenizer for the text formats (ASF, AMC, BVH, truth files): tolerates CRLF and
// LF, counts lines for error messages, and can look one line ahead; the file reader that refuses
// what is not text; and the token parsers the readers share.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "mocapseg/acclaim.hpp"

namespace mocapseg {

/// The longest line a reader takes: a real ASF, AMC or BVH line is under 10 KB (a BVH frame line
/// of a few hundred joints a few KB), so a longer one means the file is not text (/dev/zero, an
/// image), and refusing it bounds what reading such a file holds in memory.
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

/// Counts the lines of a file as its bytes arrive and refuses, at the line they occur on, what no
/// text file holds: a NUL byte, or a line longer than kMaxLineBytes.
class TextCheck {
 public:
  explicit TextCheck(const std::string& path) : path_(path) {}

  void scan(std::string_view bytes) {
    for (const char byte : bytes) {
      if (byte == '\n') {
        ++line_;
        line_bytes_ = 0;
        continue;
      }
      ++line_bytes_;
      if (byte == '\0')
        throw ParseError(path_, line_,
                         "expected text, got a NUL byte at column " + std::to_string(line_bytes_) +
                             " (a binary file?)");
      if (line_bytes_ > kMaxLineBytes)
        throw ParseError(path_, line_,
                         "expected a line of at most " + std::to_string(kMaxLineBytes) +
                             " bytes, got a longer one (not a text file?)");
    }
  }

 private:
  const std::string& path_;
  int line_ = 1;
  std::size_t line_bytes_ = 0;  // of the current line so far
};

/// A whole file as text, read in chunks and checked as it comes (TextCheck), so a file that is not
/// text is refused without reading it all. Throws ParseError naming the file and line at a NUL
/// byte or an overlong line, std::runtime_error naming the path when it cannot be opened.
inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  TextCheck check(path);
  std::string text;
  std::array<char, 1 << 16> chunk;
  while (in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())) || in.gcount() > 0) {
    const std::string_view bytes(chunk.data(), static_cast<std::size_t>(in.gcount()));
    check.scan(bytes);
    text.append(bytes);
  }
  return text;
}

/// Parses a whole token as a finite double (NaN and infinities are rejected).
inline bool parse_finite(std::string_view token, double& value) {
  const char* end = token.data() + token.size();
  const auto [stop, error] = std::from_chars(token.data(), end, value);
  return error == std::errc() && stop == end && std::isfinite(value);
}

/// Parses a whole token as an int, or nothing (trailing junk and overflow both count as "not an
/// int").
inline std::optional<int> parse_int(std::string_view token) {
  int value = 0;
  const char* end = token.data() + token.size();
  const auto [stop, error] = std::from_chars(token.data(), end, value);
  if (error != std::errc() || stop != end) return std::nullopt;
  return value;
}

/// True when `token` could be the start of a number cut short by truncation ("-", "1e-", "0.").
inline bool number_prefix(std::string_view token) {
  return token.find_first_not_of("0123456789+-.eE") == std::string_view::npos;
}

class TextLines {
 public:
  explicit TextLines(std::string_view text) : text_(text) {}

  /// Advances to the next line; false at end of text.
  bool next() {
    if (has_peek_) {
      has_peek_ = false;
      current_ = peek_line_;
      current_tokens_.swap(peek_tokens_);
      position_ = peek_position_;
    } else {
      if (!read_line(position_, current_, current_tokens_)) return false;
    }
    ++number_;
    return true;
  }

  /// True if a further line exists; its tokens are then in peek_tokens().
  bool peek() {
    if (!has_peek_) {
      peek_position_ = position_;
      has_peek_ = read_line(peek_position_, peek_line_, peek_tokens_);
    }
    return has_peek_;
  }

  /// True when the next line starts a new ':section' (or there is no next line).
  bool peek_starts_section() {
    if (!peek()) return true;
    return !peek_tokens_.empty() && peek_tokens_[0][0] == ':';
  }

  [[nodiscard]] bool at_last_line() { return !peek(); }
  [[nodiscard]] const std::vector<std::string_view>& tokens() const { return current_tokens_; }
  [[nodiscard]] const std::vector<std::string_view>& peek_tokens() const { return peek_tokens_; }
  [[nodiscard]] std::string_view text() const { return current_; }
  /// 1-based number of the current line.
  [[nodiscard]] int number() const { return number_; }

 private:
  bool read_line(std::size_t& position, std::string_view& line,
                 std::vector<std::string_view>& tokens) const {
    if (position >= text_.size()) return false;
    std::size_t end = text_.find('\n', position);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(position, end - position);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    position = end + 1;
    tokenize(line, tokens);
    return true;
  }

  static void tokenize(std::string_view line, std::vector<std::string_view>& tokens) {
    tokens.clear();
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      const std::size_t start = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i > start) tokens.push_back(line.substr(start, i - start));
    }
  }

  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

  std::string_view text_;
  std::size_t position_ = 0;
  std::string_view current_;
  std::vector<std::string_view> current_tokens_;
  bool has_peek_ = false;
  std::size_t peek_position_ = 0;
  std::string_view peek_line_;
  std::vector<std::string_view> peek_tokens_;
  int number_ = 0;
};

}  // namespace mocapseg
