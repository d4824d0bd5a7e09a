#include "client/cpp/json_files.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <sstream>

namespace grasp::client {

namespace {

// protobuf reports a syntax error as "description\n<text around the error>\n<spaces>^". Finds that
// excerpt in the text to name the line and column; the message as is when it is not found.
std::string LocateSyntaxError(const std::string& text, const std::string& message) {
  const size_t first = message.find('\n');
  const size_t caret_line = message.rfind('\n');
  if (first == std::string::npos || caret_line <= first) return message;
  const std::string excerpt = message.substr(first + 1, caret_line - first - 1);
  const size_t caret = message.find('^', caret_line);
  if (excerpt.empty() || caret == std::string::npos) return message;
  const size_t at = text.find(excerpt);
  if (at == std::string::npos || text.find(excerpt, at + 1) != std::string::npos) return message;
  const size_t offset = std::min(text.size(), at + (caret - caret_line - 1));
  int line = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(offset - line_start + 1) +
         ": " + message.substr(0, first);
}

}  // namespace

std::string ParseJson(const std::string& text, google::protobuf::Message* message) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(text, message, options);
  if (status.ok()) return "";
  return LocateSyntaxError(text, std::string(status.message()));
}

std::string ReadJsonFile(const std::string& path, google::protobuf::Message* message) {
  std::ostringstream text;
  if (path == "-") {
    text << std::cin.rdbuf();
  } else {
    std::ifstream in(path);
    if (!in) return "cannot read " + path;
    text << in.rdbuf();
  }
  const std::string error = ParseJson(text.str(), message);
  return error.empty() ? "" : path + ": " + error;
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

}  // namespace grasp::client
