#pragma once
// Parsers for the text files of a TUM RGB-D recording and the colour/depth association.
//
// Line rules (all files): '#' starts a comment line, blank lines are ignored, fields are separated
// by spaces or tabs, a trailing '\r' is ignored. Timestamps are seconds and must increase strictly.
// A last line without its '\n' is what a crash or a full disk leaves behind: in index files it is
// dropped if it does not parse (a cut file name is caught when the image is missing); in tables of
// numbers it is always dropped (a cut number still parses). Either way `truncated_tail` reports it. Every other defect is a RecordingError
// "<file>:<line>: <what was expected>". Not real-time safe (allocates).
#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "tissuetrack/recording/error.hpp"

namespace tt::recording {

// One `timestamp filename` line of rgb.txt / depth.txt / truth/surface.txt.
struct IndexEntry {
  double stamp_s = 0.0;
  std::string stamp_text;  // the timestamp exactly as written (TUM file names reuse it)
  std::string file;        // relative to the recording directory
  int line = 0;            // 1-based line number in the index file
};

struct IndexFile {
  std::string name;  // file name used in messages
  std::vector<IndexEntry> entries;
  bool truncated_tail = false;  // an incomplete last line was dropped
  // The last entry came from a line without '\n': readers check that its file exists (a cut file name).
  bool last_unterminated = false;
};

// `name` stands in for the file name in messages.
IndexFile parse_index(std::string_view text, const std::string& name);
// Reads and parses a file; a missing or unreadable file is a RecordingError naming it.
IndexFile read_index(const std::filesystem::path& file);

// One line of a table of numbers whose first column is a timestamp (groundtruth.txt,
// truth/tool_pose.txt, truth/tool_force.txt).
struct TableRow {
  double stamp_s = 0.0;
  std::string stamp_text;
  std::vector<double> values;  // the columns after the timestamp
  int line = 0;
};
struct TableFile {
  std::string name;
  std::vector<TableRow> rows;
  bool truncated_tail = false;
};
// Every row must have exactly 1 + `value_columns` finite numbers.
TableFile parse_table(std::string_view text, const std::string& name, std::size_t value_columns);
TableFile read_table(const std::filesystem::path& file, std::size_t value_columns);

// A pose `t tx ty tz qx qy qz qw` (TUM groundtruth.txt): the transform that maps points of the
// moving frame into the reference frame; quaternion normalised on reading.
struct PoseStamped {
  double stamp_s = 0.0;
  std::array<double, 3> translation_m{0, 0, 0};
  std::array<double, 4> quaternion_xyzw{0, 0, 0, 1};
};
// A quaternion whose norm is not within 1 +- 0.01 is an error naming the line.
std::vector<PoseStamped> parse_trajectory(std::string_view text, const std::string& name);
std::vector<PoseStamped> read_trajectory(const std::filesystem::path& file);

// A colour/depth pair found by association (indices into the two index files).
struct AssociatedPair {
  std::size_t colour = 0;
  std::size_t depth = 0;
};
// TUM associate.py: all pairs with |t_colour - (t_depth + offset)| < max_difference, taken greedily
// by increasing difference, each entry used at most once, returned in colour order.
std::vector<AssociatedPair> associate(const std::vector<IndexEntry>& colour,
                                      const std::vector<IndexEntry>& depth,
                                      double max_difference_s = 0.02, double offset_s = 0.0);

// Timestamp text as the recorder writes it: fixed, 6 decimals (TUM style, e.g. 1305031102.175304).
std::string format_stamp(double stamp_s);

}  // namespace tt::recording
