// SPDX-License-Identifier: Apache-2.0
// cv::FileStorage on a small YAML or XML file's text, after refusing what its parsers break on.
#include "common/file_storage.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <exception>
#include <map>
#include <string_view>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <opencv2/core.hpp>

namespace edgetrack {
namespace {

constexpr int kMaxFlowNesting = 32;      // open [ and { (or XML elements) at once
constexpr std::size_t kMaxIndent = 128;  // leading spaces and "- " of a line: block nesting

bool isSeparator(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == '[' || c == ']' ||
         c == '{' || c == '}' || c == ':';
}

// True for an integer literal (digits, an optional sign) beyond 32 bits.
bool outOfIntRange(std::string_view token) {
  std::size_t i = token.empty() || (token[0] != '+' && token[0] != '-') ? 0 : 1;
  if (i == token.size()) return false;
  for (std::size_t j = i; j < token.size(); ++j) {
    if (token[j] < '0' || token[j] > '9') return false;
  }
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(token.data() + i, token.data() + token.size(), v);
  if (ec != std::errc() || end != token.data() + token.size()) return true;
  if (token[0] == '-') v = -v;
  return v > INT32_MAX || v < INT32_MIN;
}

// XML: element nesting, and integers beyond 32 bits in element text.
std::string scanXml(const std::string& text) {
  int depth = 0;
  std::size_t line = 1;
  bool inTag = false;
  std::size_t word = std::string::npos;  // start of the current word of element text
  for (std::size_t i = 0; i <= text.size(); ++i) {
    const char c = i < text.size() ? text[i] : '\0';
    const bool space = c == ' ' || c == '\t' || c == '\n' || c == '\r';
    if (word != std::string::npos && (c == '<' || c == '\0' || space)) {
      const std::string_view token(text.data() + word, i - word);
      if (outOfIntRange(token)) return fmt::format("{}: integer {} is out of range", line, token);
      word = std::string::npos;
    }
    if (i == text.size()) break;
    if (c == '\n') ++line;
    if (c == '<') {
      inTag = true;
      if (i + 1 < text.size()) {
        const char next = text[i + 1];
        if (next == '?' && i != text.find_first_not_of(" \t\r\n")) {
          // Only the declaration: FileStorage's XML parser read through a null pointer on an
          // unterminated "<?xml a=" further in.
          return fmt::format("{}: \"<?\" other than the XML declaration", line);
        }
        if (next == '/') {
          --depth;
        } else if (next != '?' && next != '!' && ++depth > kMaxFlowNesting) {
          return fmt::format("{}: elements nested more than {} deep", line, kMaxFlowNesting);
        }
      }
    } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '>') {
      --depth;
    } else if (c == '>') {
      inTag = false;
    } else if (!inTag && !space && word == std::string::npos) {
      word = i;
    }
  }
  return {};
}

// YAML (and JSON, its flow style): flow nesting, block nesting by indentation, integers beyond
// 32 bits, and a top-level key given twice. Returns "" or "LINE: why".
std::string scanYaml(const std::string& text) {
  std::map<std::string, std::size_t> topKeys;  // key -> first line
  int depth = 0;
  std::size_t line = 1;
  std::size_t i = 0;
  while (i < text.size()) {
    // The start of a line: its indentation, and a top-level key.
    const std::size_t lineStart = i;
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '-')) ++i;
    if (i - lineStart > kMaxIndent) {
      return fmt::format("{}: indented or nested more than {} columns deep", line, kMaxIndent);
    }
    const std::size_t lineEnd = std::min(text.find('\n', lineStart), text.size());
    // "---" starts a document at the start of a line; FileStorage's YAML parser loops for ever on
    // one inside a line after an indented key (" c:l\no---s\n."). Calibration files have none.
    if (std::string_view(text.data() + lineStart, lineEnd - lineStart).find("---", 1) !=
        std::string_view::npos) {
      return fmt::format("{}: \"---\" inside a line", line);
    }
    // An empty key (a line whose first character after its indentation is ':'): FileStorage's
    // YAML parser loops for ever on one after an indented first key (" i:zl6\n:-2\n-2\n").
    if (i < lineEnd && text[i] == ':') return fmt::format("{}: a ':' with no key before it", line);
    if (depth == 0 && i == lineStart && i < lineEnd &&
        std::strchr("#%.[{\"'\r", text[i]) == nullptr) {
      const std::string_view rest(text.data() + i, lineEnd - i);
      for (std::size_t c = rest.find(':'); c != std::string_view::npos; c = rest.find(':', c + 1)) {
        if (c + 1 == rest.size() || rest[c + 1] == ' ' || rest[c + 1] == '\t' ||
            rest[c + 1] == '\r') {
          std::string key(rest.substr(0, c));
          while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
          const auto [it, fresh] = topKeys.emplace(key, line);
          if (!fresh) {
            return fmt::format("{}: key {} given twice (first on line {})", line, key, it->second);
          }
          break;
        }
      }
    }
    // The rest of the line, and any quoted scalar that runs on past it.
    while (i < text.size() && text[i] != '\n') {
      const char c = text[i];
      const bool tokenStart = i == 0 || isSeparator(text[i - 1]);
      if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t')) {
        i = lineEnd;
        break;
      }
      if ((c == '"' || c == '\'') && tokenStart) {
        for (++i; i < text.size(); ++i) {
          if (text[i] == '\n') ++line;
          if (c == '"' && text[i] == '\\') {
            ++i;
          } else if (text[i] == c) {
            if (c == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
              ++i;
            } else {
              break;
            }
          }
        }
        ++i;
        continue;
      }
      if (c == '[' || c == '{') {
        if (++depth > kMaxFlowNesting) {
          return fmt::format("{}: [ and {{ nested more than {} deep", line, kMaxFlowNesting);
        }
      } else if ((c == ']' || c == '}') && depth > 0) {
        --depth;
      } else if (tokenStart && !isSeparator(c)) {
        // A '#' right after a separator (",#") starts no comment here: it is the token's first
        // character, so that the scan moves on past it.
        std::size_t e = i + 1;
        while (e < text.size() && !isSeparator(text[e]) && text[e] != '#') ++e;
        const std::string_view token(text.data() + i, e - i);
        if (outOfIntRange(token)) {
          return fmt::format("{}: integer {} is out of range", line, token);
        }
        i = e;
        continue;
      }
      ++i;
    }
    if (i < text.size()) {
      ++line;
      ++i;
    }
  }
  return {};
}

}  // namespace

std::string readFileStorageInt(const cv::FileNode& parent, const char* key, int* value) {
  const cv::FileNode node = parent[key];
  if (node.empty() || node.isNone()) return fmt::format("{}: missing", key);
  if (!node.isInt()) return fmt::format("{}: must be an integer", key);
  *value = static_cast<int>(node);
  return {};
}

std::string readFileStorageMatrix(const cv::FileNode& node, const char* key, int maxSide,
                                  cv::Mat* value) {
  if (!node.isMap()) return fmt::format("{}: must be an !!opencv-matrix", key);
  // Only floating point: "u" would read the values as bytes (fx 500 becomes 244).
  const cv::FileNode dt = node["dt"];
  if (dt.empty() || !dt.isString() || (dt.string() != "d" && dt.string() != "f")) {
    return fmt::format("{}: dt must be d or f (floating point)", key);
  }
  // FileStorage allocates rows x cols before it reads the data: a corrupt size must not become
  // gigabytes.
  int rows = 0, cols = 0;
  if (auto e = readFileStorageInt(node, "rows", &rows); !e.empty())
    return fmt::format("{}.{}", key, e);
  if (auto e = readFileStorageInt(node, "cols", &cols); !e.empty())
    return fmt::format("{}.{}", key, e);
  if (rows < 1 || cols < 1 || rows > maxSide || cols > maxSide) {
    return fmt::format("{}: rows and cols must be in 1..{}, got {}x{}", key, maxSide, rows, cols);
  }
  cv::Mat m;
  node >> m;
  if (m.empty()) return fmt::format("{}: must be a non-empty !!opencv-matrix", key);
  if (m.channels() != 1) return fmt::format("{}: must have one channel", key);
  m.convertTo(*value, CV_64F);
  return {};
}

std::string readFileStorageText(std::string text, const std::string& path, std::size_t maxBytes,
                                const std::function<std::string(const cv::FileNode&)>& read) {
  if (text.size() > maxBytes) {
    return fmt::format("{}: {} bytes, more than the {} bytes allowed", path, text.size(), maxBytes);
  }
  // FileStorage parses C strings: with a NUL inside, its XML parser read through a null pointer.
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    return fmt::format("{}:{}: a NUL byte: not a text file", path,
                       1 + std::count(text.begin(), text.begin() + nul, '\n'));
  }
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const bool xml = first != std::string::npos && text[first] == '<';
  if (const std::string e = xml ? scanXml(text) : scanYaml(text); !e.empty()) {
    return fmt::format("{}:{}", path, e);
  }
  // FileStorage knows a file by its first bytes ("%YAML", "<?xml", "{"); ROS writes YAML without
  // the %YAML line, so it is given one (OpenCV's line numbers then count it too).
  if (!xml && text.compare(first == std::string::npos ? 0 : first, 1, "{") != 0 &&
      text.compare(0, 5, "%YAML") != 0) {
    text.insert(0, "%YAML:1.0\n");
  }
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) {
      return fmt::format("{}: cannot be read as YAML or XML", path);
    }
    if (!fs.root().isMap()) {
      return fmt::format("{}: top level must be a mapping", path);
    }
    if (const std::string e = read(fs.root()); !e.empty()) return fmt::format("{}: {}", path, e);
    return {};
  } catch (const cv::Exception& e) {
    // FileStorage throws on syntax errors; the message carries OpenCV's line number.
    return fmt::format("{}: not a valid YAML/XML file: {}", path, e.err);
  } catch (const std::exception& e) {
    // FileStorage also lets the standard library's own through (std::length_error from
    // corrupt YAML): the caller gets a refusal, not std::terminate.
    return fmt::format("{}: not a valid YAML/XML file: {}", path, e.what());
  }
}

}  // namespace edgetrack
