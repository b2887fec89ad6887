#pragma once
// File and folder names of a recording (the TUM RGB-D layout plus camera.yaml and truth/).
// docs/recording-format.md describes every file.
namespace tt::recording::layout {

inline constexpr const char* kCameraFile = "camera.yaml";
inline constexpr const char* kColourIndex = "rgb.txt";
inline constexpr const char* kDepthIndex = "depth.txt";
inline constexpr const char* kColourDir = "rgb";
inline constexpr const char* kDepthDir = "depth";
inline constexpr const char* kGroundTruth = "groundtruth.txt";  // camera pose in the board frame
inline constexpr const char* kToolPose = "tool.txt";       // the robot's kinematic tool pose
inline constexpr const char* kToolFile = "tool.yaml";      // the instrument's geometry
// Stereo recordings: the left view is rgb.txt / rgb/, the right one these, and stereo.yaml.
inline constexpr const char* kStereoFile = "stereo.yaml";
inline constexpr const char* kRightIndex = "right.txt";
inline constexpr const char* kRightDir = "right";
inline constexpr const char* kTruthDir = "truth";
inline constexpr const char* kTruthInfo = "truth/truth.yaml";
inline constexpr const char* kTruthSurfaceIndex = "truth/surface.txt";
inline constexpr const char* kTruthSurfaceDir = "truth/surface";
inline constexpr const char* kTruthToolPose = "truth/tool_pose.txt";
inline constexpr const char* kTruthToolForce = "truth/tool_force.txt";

}  // namespace tt::recording::layout
