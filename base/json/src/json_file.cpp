#include "tissuetrack/json/json_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace tt::json {

std::string to_text(const Json& value) {
  // Replacement instead of an exception for invalid UTF-8: a report names paths and messages as
  // they came, and must still be written.
  return value.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

void write_file(const std::filesystem::path& file, const Json& value) {
  const std::string text = to_text(value);
  const std::filesystem::path tmp = file.string() + ".partial";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error(file.string() + ": cannot be opened for writing (" + std::strerror(errno) + ")");
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool flushed = std::fflush(f) == 0 && std::ferror(f) == 0;
  const bool ok = std::fclose(f) == 0 && wrote && flushed;
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, file, ec);
  if (!ok || ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(file.string() + ": could not be written (" + (ok ? ec.message() : std::string("disk full?")) + ")");
  }
}

Json read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot be opened for reading (" + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return Json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(file.string() + ": not JSON (at byte " + std::to_string(e.byte) + ": " + e.what() + ")");
  }
}

}  // namespace tt::json
