// SPDX-License-Identifier: Apache-2.0
// Reads one TOML table with a clear message for every bad key: shared by every file we parse.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <toml.hpp>

#include "common/text_file.h"

namespace edgetrack {

/// Thrown by TomlTableReader only inside a parser, which runs before any frame: the parser's
/// boundary turns it into its error message. Exceptions keep every check one line long there.
struct TomlError {
  std::string message;  ///< "FILE:LINE: key.path: why"
};

/// One TOML table. Every get* names the key as asked for, so finish() can refuse the keys nobody
/// asked for: a misspelt key must not silently fall back to a default.
class TomlTableReader {
 public:
  TomlTableReader(const toml::value& table, std::string prefix, std::string file)
      : table_(table), prefix_(std::move(prefix)), file_(std::move(file)) {
    if (!table_.is_table()) fail(table_, "", "must be a table");
  }

  [[noreturn]] void fail(const toml::value& at, const std::string& key,
                         const std::string& why) const {
    const std::string name = key.empty() ? prefix_ : (prefix_.empty() ? key : prefix_ + "." + key);
    throw TomlError{fmt::format("{}: {}: {}", where(at), name, why)};
  }

  const toml::value* find(const std::string& key) {
    known_.insert(key);
    const auto& t = table_.as_table();
    const auto it = t.find(key);
    return it == t.end() ? nullptr : &it->second;
  }

  double number(const toml::value& v, const std::string& key) const {
    if (v.is_floating()) return v.as_floating();
    if (v.is_integer()) return static_cast<double>(v.as_integer());
    fail(v, key, "must be a number");
  }

  void getString(const std::string& key, std::string& out,
                 std::initializer_list<const char*> allowed = {}) {
    const toml::value* v = find(key);
    if (v == nullptr) return;
    if (!v->is_string()) fail(*v, key, "must be a string");
    std::string s = v->as_string();
    if (allowed.size() > 0) {
      bool ok = false;
      std::string list;
      for (const char* a : allowed) {
        ok = ok || s == a;
        list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", a);
      }
      if (!ok) fail(*v, key, fmt::format("must be one of {}, got \"{}\"", list, s));
    }
    out = std::move(s);
  }

  void getBool(const std::string& key, bool& out) {
    const toml::value* v = find(key);
    if (v == nullptr) return;
    if (!v->is_boolean()) fail(*v, key, "must be true or false");
    out = v->as_boolean();
  }

  /// A number that must be finite and lie in [lo, hi]; loOpen excludes lo itself.
  void getDouble(const std::string& key, double& out, double lo, double hi, bool loOpen = false) {
    const toml::value* v = find(key);
    if (v == nullptr) return;
    const double d = number(*v, key);
    if (!std::isfinite(d)) fail(*v, key, fmt::format("must be a finite number, got {}", d));
    if (d < lo || d > hi || (loOpen && d == lo)) {
      fail(*v, key, fmt::format("must be {} {} and <= {}, got {}", loOpen ? ">" : ">=", lo, hi, d));
    }
    out = d;
  }

  /// An integer. toml11 saturates a literal beyond 64 bits to INT64_MAX or INT64_MIN, so those
  /// two cannot be told from an overflow and are refused.
  int64_t integer(const toml::value& v, const std::string& key) const {
    if (!v.is_integer()) fail(v, key, "must be an integer");
    const int64_t i = v.as_integer();
    if (i == INT64_MAX || i == INT64_MIN) fail(v, key, "is beyond the 64-bit integer range");
    return i;
  }

  /// An integer in [lo, hi], checked before it is narrowed to Int.
  template <typename Int>
  void getInt(const std::string& key, Int& out, int64_t lo, int64_t hi) {
    const toml::value* v = find(key);
    if (v == nullptr) return;
    const int64_t i = integer(*v, key);
    if (i < lo || i > hi) fail(*v, key, fmt::format("must be in {}..{}, got {}", lo, hi, i));
    out = static_cast<Int>(i);
  }

  template <std::size_t N>
  void getArray(const std::string& key, std::array<double, N>& out, double lo, double hi) {
    const toml::value* v = find(key);
    if (v == nullptr) return;
    if (!v->is_array() || v->as_array().size() != N) {
      fail(*v, key, fmt::format("must be an array of {} numbers", N));
    }
    for (std::size_t i = 0; i < N; ++i) {
      const double d = number(v->as_array()[i], key);
      if (!std::isfinite(d) || d < lo || d > hi) {
        fail(*v, key, fmt::format("values must lie in [{}, {}], got {}", lo, hi, d));
      }
      out[i] = d;
    }
  }

  void finish() const {
    for (const auto& [key, value] : table_.as_table()) {
      if (known_.count(key) == 0) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        fail(value, key, fmt::format("unknown key (known here: {})", list));
      }
    }
  }

 private:
  std::string where(const toml::value& v) const {
    const auto loc = v.location();
    const std::string& file =
        loc.file_name().empty() || loc.file_name() == "unknown file" ? file_ : loc.file_name();
    return loc.line() == 0 ? file : fmt::format("{}:{}", file, loc.line());
  }

  const toml::value& table_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> known_;
};

/// toml11 parses arrays, inline tables and dotted keys recursively, and a long dotted key in time
/// that grows faster than its length: a few KiB of `[` overflow its stack, a 200 KB key takes a
/// minute. Real files nest a few levels and have short keys, so deeper or longer is refused here,
/// before toml11 sees the text.
inline constexpr std::size_t kMaxTomlNesting = 32;     ///< open arrays and inline tables at once
inline constexpr std::size_t kMaxTomlKeyBytes = 1024;  ///< a key, dotted or a table header

/// The line (from 1) of the first byte of `text` that is not valid UTF-8 (an overlong form, a
/// surrogate, beyond U+10FFFF, a stray or missing continuation byte), or 0 if there is none.
inline std::size_t firstInvalidUtf8Line(const std::string& text) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      line += c == '\n';
      ++i;
      continue;
    }
    const std::size_t n = c >= 0xc2 && c <= 0xdf   ? 2
                          : c >= 0xe0 && c <= 0xef ? 3
                          : c >= 0xf0 && c <= 0xf4 ? 4
                                                   : 0;
    if (n == 0 || i + n > text.size()) return line;
    for (std::size_t k = 1; k < n; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) & 0xc0) != 0x80) return line;
    }
    const auto c1 = static_cast<unsigned char>(text[i + 1]);
    if ((c == 0xe0 && c1 < 0xa0) || (c == 0xed && c1 > 0x9f) || (c == 0xf0 && c1 < 0x90) ||
        (c == 0xf4 && c1 > 0x8f)) {
      return line;  // overlong, a surrogate, or beyond U+10FFFF
    }
    i += n;
  }
  return 0;
}

/// Scans TOML `text` for nesting and key length (outside strings and comments), and for UTF-8
/// validity, without parsing it. Returns "" or "NAME:LINE: why".
inline std::string checkTomlShape(const std::string& text, const std::string& name) {
  if (text.size() > kMaxTextFileBytes) {
    return fmt::format("{}: {} bytes, more than the {} bytes allowed", name, text.size(),
                       kMaxTextFileBytes);
  }
  // TOML is UTF-8, and toml11 reads outside its buffer when it reports a string that is not.
  if (const std::size_t bad = firstInvalidUtf8Line(text); bad != 0) {
    return fmt::format("{}:{}: not valid UTF-8", name, bad);
  }
  enum class In { kCode, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };
  In in = In::kCode;
  std::string open;  // '[' or '{' for each array or inline table not yet closed
  std::size_t line = 1, keyLine = 1, keyBytes = 0;
  bool inKey = true;  // the key part of `key = value`, of a table header, or in an inline table
  const auto startKey = [&] {
    inKey = true;
    keyBytes = 0;
    keyLine = line;
  };
  const auto startsAt = [&](std::size_t i, const char* three) {
    return text.compare(i, 3, three) == 0;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (inKey && c != '\n' && c != '=' && ++keyBytes > kMaxTomlKeyBytes) {
      return fmt::format("{}:{}: a key longer than {} bytes", name, keyLine, kMaxTomlKeyBytes);
    }
    switch (in) {
      case In::kComment:
        if (c == '\n') {
          in = In::kCode;
          if (open.empty()) startKey();
        }
        continue;
      case In::kBasic:
      case In::kMultiBasic:
        if (c == '\\' && i + 1 < text.size()) {
          if (text[++i] == '\n') ++line;
        } else if (in == In::kBasic && (c == '"' || c == '\n')) {
          in = In::kCode;
        } else if (in == In::kMultiBasic && startsAt(i, "\"\"\"")) {
          in = In::kCode;
          i += 2;
        }
        continue;
      case In::kLiteral:
        if (c == '\'' || c == '\n') in = In::kCode;
        continue;
      case In::kMultiLiteral:
        if (startsAt(i, "'''")) {
          in = In::kCode;
          i += 2;
        }
        continue;
      case In::kCode:
        break;
    }
    switch (c) {
      case '#':
        in = In::kComment;
        if (open.empty()) inKey = false;
        break;
      case '"':
        in = startsAt(i, "\"\"\"") ? In::kMultiBasic : In::kBasic;
        i += in == In::kMultiBasic ? 2 : 0;
        break;
      case '\'':
        in = startsAt(i, "'''") ? In::kMultiLiteral : In::kLiteral;
        i += in == In::kMultiLiteral ? 2 : 0;
        break;
      case '\n':
        if (open.empty()) startKey();
        break;
      case '=':
        inKey = false;
        break;
      case '[':
      case '{':
        // A `[` in a key is a table header's, not an array.
        if (inKey && open.empty()) break;
        open.push_back(c);
        if (open.size() > kMaxTomlNesting) {
          return fmt::format("{}:{}: arrays and inline tables nested more than {} deep", name, line,
                             kMaxTomlNesting);
        }
        if (c == '{') startKey();
        break;
      case ']':
      case '}':
        if (!open.empty()) open.pop_back();
        break;
      case ',':
        if (!open.empty() && open.back() == '{') startKey();
        break;
      default:
        break;
    }
  }
  return {};
}

/// Parses TOML `text` and hands its root to `read`, which returns the parsed value or throws
/// TomlError (TomlTableReader::fail). Every failure (bad TOML, a refused key, anything toml11
/// throws) becomes nullopt with *error saying where, `name` standing in for the file name.
template <typename Read>
auto parseTomlText(const std::string& text, const std::string& name, std::string* error, Read read)
    -> std::optional<decltype(read(std::declval<const toml::value&>()))> {
  if (std::string e = checkTomlShape(text, name); !e.empty()) {
    if (error) *error = std::move(e);
    return std::nullopt;
  }
  try {
    std::istringstream in(text);
    const toml::value root = toml::parse(in, name);
    return read(root);
  } catch (const TomlError& e) {
    if (error) *error = e.message;
  } catch (const toml::syntax_error& e) {
    if (error) *error = fmt::format("{}: not valid TOML:\n{}", name, e.what());
  } catch (const std::exception& e) {
    if (error) *error = fmt::format("{}: {}", name, e.what());
  }
  return std::nullopt;
}

/// The whole of a regular file of at most kMaxTextFileBytes; false with *error "PATH: why".
inline bool readTextFile(const std::string& path, std::string* text, std::string* error) {
  return readBoundedTextFile(path, kMaxTextFileBytes, text, error);
}

}  // namespace edgetrack
