#pragma once
// One JSON library for every report: nlohmann::ordered_json keeps keys in the order they were
// written, so a report reads top-down as it was assembled. Not for real-time paths (allocates).
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace tt::json {

using Json = nlohmann::ordered_json;

// Two-space indented text with a final newline. Non-finite numbers become null (JSON has no NaN).
[[nodiscard]] std::string to_text(const Json& value);

// Writes beside `file` and renames over it: a full disk leaves the previous file or none, never a
// cut one. Throws std::runtime_error naming the file and the cause.
void write_file(const std::filesystem::path& file, const Json& value);

// Parses a whole file. Throws std::runtime_error naming the file, and the byte where parsing
// stopped for text that is not JSON.
[[nodiscard]] Json read_file(const std::filesystem::path& file);

}  // namespace tt::json
