#include "client/cpp/json_files.h"

#include <fstream>
#include <iostream>
#include <sstream>

#include <google/protobuf/util/json_util.h>

namespace grasp::client {

std::string ParseJson(const std::string& text, google::protobuf::Message* message) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(text, message, options);
  if (status.ok()) return "";
  return std::string(status.message());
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
