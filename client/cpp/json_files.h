#pragma once
/// @file
/// Batch and condition files: the canonical proto3 JSON of the request messages, read and written
/// with protobuf's own JSON mapping.

#include <google/protobuf/message.h>

#include <string>

namespace grasp::client {

/// Parses `text` (proto3 JSON) into `message`. Unknown fields are an error. On failure returns a
/// message naming where the text went wrong: the line and column when protobuf reports an offset,
/// and protobuf's own description (which names the field for type errors).
std::string ParseJson(const std::string& text, google::protobuf::Message* message);

/// Reads `path` ("-" for standard input) and parses it; returns an error message or "".
std::string ReadJsonFile(const std::string& path, google::protobuf::Message* message);

/// Canonical proto3 JSON (lowerCamelCase names), indented.
std::string ToJson(const google::protobuf::Message& message);

}  // namespace grasp::client
