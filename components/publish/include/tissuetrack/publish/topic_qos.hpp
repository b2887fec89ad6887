#pragma once
// The QoS of every topic, in one place so the node's writers and the console's readers agree.
// The reasons are in docs/dds-topics.md.
#include "tissuetrack/publish/config.hpp"
#include "tissuetrack/publish/dds.hpp"

namespace tt::publish {

enum class TopicKind { kSurfaceModel, kDeformedSurface, kForceLevel, kCameraPose, kNodeHealth, kCameraImage, kCameraCalibration,
                       kToolPose };
inline constexpr int kTopicCount = 8;

const char* topic_name(TopicKind kind);
const dds_topic_descriptor_t* topic_type(TopicKind kind);

Qos writer_qos(TopicKind kind, const PublishConfig& config);
// The console requests the deadline from its own configuration; a node offering a longer one does
// not match and the console reports the incompatible QoS.
Qos reader_qos(TopicKind kind, const PublishConfig& config);

}  // namespace tt::publish
