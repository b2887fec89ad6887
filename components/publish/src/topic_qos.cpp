#include "tissuetrack/publish/topic_qos.hpp"

#include "tissuetrack/topics/topics.hpp"

namespace tt::publish {

const char* topic_name(TopicKind kind) {
  switch (kind) {
    case TopicKind::kSurfaceModel: return topics::kSurfaceModel;
    case TopicKind::kDeformedSurface: return topics::kDeformedSurface;
    case TopicKind::kForceLevel: return topics::kForceLevel;
    case TopicKind::kCameraPose: return topics::kCameraPose;
    case TopicKind::kNodeHealth: return topics::kNodeHealth;
    case TopicKind::kCameraImage: return topics::kCameraImage;
    case TopicKind::kCameraCalibration: return topics::kCameraCalibration;
    case TopicKind::kToolPose: return topics::kToolPose;
  }
  return "";
}

const dds_topic_descriptor_t* topic_type(TopicKind kind) {
  switch (kind) {
    case TopicKind::kSurfaceModel: return &tissuetrack_v1_SurfaceModel_desc;
    case TopicKind::kDeformedSurface: return &tissuetrack_v1_DeformedSurface_desc;
    case TopicKind::kForceLevel: return &tissuetrack_v1_ForceLevel_desc;
    case TopicKind::kCameraPose: return &tissuetrack_v1_CameraPose_desc;
    case TopicKind::kNodeHealth: return &tissuetrack_v1_NodeHealth_desc;
    case TopicKind::kCameraImage: return &tissuetrack_v1_CameraImage_desc;
    case TopicKind::kCameraCalibration: return &tissuetrack_v1_CameraCalibration_desc;
    case TopicKind::kToolPose: return &tissuetrack_v1_ToolPose_desc;
  }
  return nullptr;
}

namespace {
Qos common(TopicKind kind, const PublishConfig& c, bool writer) {
  Qos q;
  q.keep_last(1);
  switch (kind) {
    case TopicKind::kSurfaceModel:
    case TopicKind::kCameraCalibration:
      q.reliable(c.max_blocking_ns).transient_local();
      break;
    case TopicKind::kDeformedSurface:
      q.best_effort().volatile_durability().deadline(c.deadline_ns);
      break;
    case TopicKind::kForceLevel:
      q.reliable(c.max_blocking_ns).volatile_durability().deadline(c.deadline_ns);
      // The writer offers its lease; the reader accepts any lease, it only wants to be told.
      q.liveliness_manual_by_topic(writer ? c.liveliness_lease_ns : DDS_INFINITY);
      break;
    case TopicKind::kCameraPose:
    case TopicKind::kToolPose:
      q.reliable(c.max_blocking_ns).volatile_durability();
      break;
    case TopicKind::kNodeHealth:
      q.reliable(c.max_blocking_ns).transient_local();
      break;
    case TopicKind::kCameraImage:
      q.best_effort().volatile_durability();
      break;
  }
  return q;
}
}  // namespace

Qos writer_qos(TopicKind kind, const PublishConfig& config) { return common(kind, config, true); }
Qos reader_qos(TopicKind kind, const PublishConfig& config) { return common(kind, config, false); }

}  // namespace tt::publish
