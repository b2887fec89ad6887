#pragma once
// The DDS topic contract of tissuetrack: generated C types (from idl/tissuetrack_topics.idl), their
// stable topic names and the interface version. Shared by the edge node's publisher and the console.
#include <string_view>

#include "tissuetrack_topics.h"

namespace tt::topics {

// Interface version of the types in this build; part of every topic name and type name.
inline constexpr unsigned kVersion = tissuetrack_v1_TOPICS_VERSION;
// Every tissuetrack topic name starts with this, followed by the version and '/'.
inline constexpr std::string_view kNamePrefix = "tissuetrack/v";

// Topic names: "tissuetrack/v<version>/<Type>". Cyclone accepts letters, digits, '_' and '/'.
inline constexpr const char* kSurfaceModel = "tissuetrack/v1/SurfaceModel";
inline constexpr const char* kDeformedSurface = "tissuetrack/v1/DeformedSurface";
inline constexpr const char* kForceLevel = "tissuetrack/v1/ForceLevel";
inline constexpr const char* kCameraPose = "tissuetrack/v1/CameraPose";
inline constexpr const char* kNodeHealth = "tissuetrack/v1/NodeHealth";
inline constexpr const char* kCameraImage = "tissuetrack/v1/CameraImage";
inline constexpr const char* kCameraCalibration = "tissuetrack/v1/CameraCalibration";
inline constexpr const char* kToolPose = "tissuetrack/v1/ToolPose";

// Wire ceilings from the IDL (configuration may choose smaller preallocations, never larger).
inline constexpr unsigned kMaxVertices = tissuetrack_v1_MAX_VERTICES;
inline constexpr unsigned kMaxTriangles = tissuetrack_v1_MAX_TRIANGLE_INDICES / 3;
inline constexpr unsigned kMaxReasonChars = tissuetrack_v1_MAX_REASON_CHARS;
inline constexpr unsigned kMaxNameChars = tissuetrack_v1_MAX_NAME_CHARS;
inline constexpr unsigned kMaxTasks = tissuetrack_v1_MAX_TASKS;
inline constexpr unsigned kMaxJpegBytes = tissuetrack_v1_MAX_JPEG_BYTES;

// Version parsed from a topic name "tissuetrack/v<N>/..."; 0 if the name is not a tissuetrack topic.
constexpr unsigned version_of_topic_name(std::string_view name) {
  if (name.substr(0, kNamePrefix.size()) != kNamePrefix) return 0;
  unsigned v = 0;
  std::size_t i = kNamePrefix.size();
  bool digits = false;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9') {
    v = v * 10 + static_cast<unsigned>(name[i] - '0');
    ++i;
    digits = true;
  }
  if (!digits || i >= name.size() || name[i] != '/') return 0;
  return v;
}

static_assert(version_of_topic_name(kForceLevel) == kVersion);
static_assert(version_of_topic_name("tissuetrack/v12/X") == 12);
static_assert(version_of_topic_name("other/v1/X") == 0);

}  // namespace tt::topics
