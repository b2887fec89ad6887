// `tissuetrack labels train` and `tissuetrack labels evaluate`: offline fitting and scoring of the
// force-label models (components/labelling).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/evaluation/label_frames.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/labelling/fem_features.hpp"
#include "tissuetrack/labelling/frames_csv.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/trainer.hpp"

namespace tt::app {
namespace {

namespace tl = tt::labelling;

struct SourceArgs {
  std::vector<std::string> recordings;
  std::vector<std::string> frames;
  std::string tissue_model;   // tracker model file; empty: the phantom of the tissue, prepared now
  std::string vision_config;  // empty: the shipped config/vision.yaml
  std::string pose_source;
  std::string export_frames;  // directory for the frames tables of the recordings
};

void add_source_options(CLI::App* cmd, SourceArgs& a) {
  cmd->add_option("--recordings", a.recordings, "recordings with truth/ (run through the offline tracker)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--frames", a.frames, "frames tables (CSV of tracked FEM quantities and true force)")->check(CLI::ExistingFile);
  cmd->add_option("--tissue-model", a.tissue_model,
                  "with --recordings: the tracker's model file (default: config/phantoms/TISSUE.off prepared with "
                  "config/prepare.yaml, as the simulator does)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--config", a.vision_config, "with --recordings: vision configuration (default: config/vision.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--pose-source", a.pose_source, "with --recordings: override the configured pose source")
      ->check(CLI::IsMember({"markers", "groundtruth"}));
  cmd->add_option("--export-frames", a.export_frames,
                  "with --recordings: also write each recording's frames table (CSV) into this directory");
}

// The sequences to train or evaluate on; nullptr (after a message) when none can be made. From
// recordings, `fem_model` is the tracker's model that tracks them (frames tables do not say).
std::unique_ptr<tl::FeatureSource> make_source(const SourceArgs& a, const char* verb, const std::string& tissue,
                                               tl::FemModelIdentity& fem_model) {
  fem_model = tl::FemModelIdentity{};
  if (a.recordings.empty() == a.frames.empty()) {
    std::fprintf(stderr, "tissuetrack labels %s: give either --recordings DIR... or --frames FILE...\n", verb);
    return nullptr;
  }
  if (a.recordings.empty()) {
    std::vector<std::filesystem::path> files(a.frames.begin(), a.frames.end());
    return std::make_unique<tl::FramesCsvSource>(std::move(files));
  }
  evaluation::TrackOptions o;
  o.tracker = tracking::load_tracker_config(a.vision_config.empty() ? config::default_config_dir() / "vision.yaml"
                                                                    : std::filesystem::path(a.vision_config));
  if (!a.pose_source.empty()) {
    o.tracker.pose.source = a.pose_source == "groundtruth" ? pose::PoseSource::kGroundTruth : pose::PoseSource::kMarkers;
  }
  std::shared_ptr<const fem::Model> model;
  if (!a.tissue_model.empty()) {
    model = std::make_shared<const fem::Model>(fem::load_model(a.tissue_model));
  } else {
    std::fprintf(stderr, "preparing the %s phantom's tracker model ...\n", tissue.c_str());
    model = std::make_shared<const fem::Model>(evaluation::prepare_phantom_model(tissue, config::default_config_dir()));
  }
  fem_model = tl::identify_fem_model(*model);
  std::fprintf(stderr, "running the tracker on %zu recordings ...\n", a.recordings.size());
  std::vector<std::filesystem::path> dirs(a.recordings.begin(), a.recordings.end());
  return std::make_unique<evaluation::RecordingFeatureSource>(model, std::move(dirs), o, true);
}

// Loads the sequences (tracked as `tissue` with `fem_model` when from recordings), writing their
// frames tables when asked.
std::vector<tl::Sequence> load_sequences(tl::FeatureSource& source, const SourceArgs& a, const std::string& tissue,
                                         const tl::FemModelIdentity& fem_model) {
  auto sequences = source.load();
  if (!a.recordings.empty()) {
    for (auto& s : sequences) {
      s.tissue = tissue;
      s.fem_model = fem_model;
    }
  }
  if (!a.export_frames.empty() && !a.recordings.empty()) {
    std::filesystem::create_directories(a.export_frames);
    for (std::size_t i = 0; i < sequences.size(); ++i) {
      const auto file = std::filesystem::path(a.export_frames) /
                        (std::filesystem::weakly_canonical(a.recordings[i]).filename().string() + ".csv");
      tl::write_frames_csv(sequences[i], file);
    }
  }
  return sequences;
}

// Frames tracked as another tissue than the model's are refused: its thresholds and stiffness do not
// apply to them. A table that does not say (hand-made) is taken as it is.
bool same_tissue(const std::vector<tl::Sequence>& sequences, const std::string& tissue, const char* verb) {
  for (const auto& s : sequences) {
    if (!s.tissue.empty() && s.tissue != tissue) {
      std::fprintf(stderr, "tissuetrack labels %s: refused: %s holds frames tracked as '%s', the model is for '%s'\n", verb,
                   s.name.c_str(), s.tissue.c_str(), tissue.c_str());
      return false;
    }
  }
  return true;
}

// The FEM model that tracked every sequence (unknown when one does not say); false, after a
// message, when two were tracked with different ones (their forces are not the same quantity).
bool common_fem_model(const std::vector<tl::Sequence>& sequences, tl::FemModelIdentity& out) {
  out = tl::FemModelIdentity{};
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const tl::FemModelIdentity& m = sequences[i].fem_model;
    if (!m.known()) {
      out = tl::FemModelIdentity{};
      return true;
    }
    if (i == 0) {
      out = m;
    } else if (const std::string why = tl::fem_model_mismatch(m, out); !why.empty()) {
      std::fprintf(stderr, "tissuetrack labels train: refused: %s and %s were tracked with different FEM models: %s\n",
                   sequences[0].name.c_str(), sequences[i].name.c_str(), why.c_str());
      return false;
    }
  }
  return true;
}

struct TrainArgs {
  SourceArgs source;
  std::string tissue;
  std::string out;
  std::string tissues_file;
  std::string features = tl::default_features().to_string();
  std::string fit = tl::fit_mode_name(tl::TrainOptions{}.fit);
  std::string calibration = tl::calibration_mode_name(tl::TrainOptions{}.calibration);
  int components = tl::kDefaultComponents;
  std::uint64_t seed = 1;
  int restarts = tl::EmOptions{}.restarts;
};

int run_train(const TrainArgs& a) {
  tl::FemModelIdentity fem_model;
  auto source = make_source(a.source, "train", a.tissue, fem_model);
  if (!source) return kExitUsage;
  const auto tissues = a.tissues_file.empty() ? tl::default_tissues_file() : std::filesystem::path(a.tissues_file);
  const tl::TissueEntry tissue = tl::load_tissue(tissues, a.tissue);
  tl::TrainOptions o;
  try {
    o.features = tl::FeatureSet::parse(a.features);
    o.fit = tl::fit_mode_from_name(a.fit);
    o.calibration = tl::calibration_mode_from_name(a.calibration);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "tissuetrack labels train: %s\n", e.what());
    return kExitUsage;
  }
  o.em.components = a.components;
  o.em.seed = a.seed;
  o.em.restarts = a.restarts;
  const auto sequences = load_sequences(*source, a.source, a.tissue, fem_model);
  if (!same_tissue(sequences, a.tissue, "train")) return kExitUsage;
  if (!common_fem_model(sequences, fem_model)) return kExitUsage;
  tl::LabelModel model = tl::train_label_model(a.tissue, tissue.thresholds, sequences, o);
  model.fem_model = fem_model;
  tl::save_label_model(model, a.out);
  const auto& t = model.training;
  std::printf("trained %s model: %d components (%s fit), features %s\n", model.tissue.c_str(), model.mixture.components(),
              t.fit.c_str(), model.features.to_string().c_str());
  std::printf("training frames: %zu from %zu recordings (risk-free %zu, minimal %zu, potential %zu, risk %zu)\n", t.frames,
              t.recordings, t.level_frames[0], t.level_frames[1], t.level_frames[2], t.level_frames[3]);
  // A level with no training frame is one the model can never show: say which, before anyone ships it.
  for (std::size_t l = 0; l < tl::kLevelCount; ++l) {
    if (t.level_frames[l] == 0) {
      std::fprintf(stderr,
                   "tissuetrack labels train: WARNING: no training frame is of level '%s' (true force in its range): "
                   "the model cannot show it; record presses that reach it\n",
                   tl::level_name(static_cast<tl::Level>(l)));
    }
  }
  std::printf("force calibration: gain %.6g, offset %.6g N\n", model.force.gain, model.force.offset_n);
  std::printf("on the training frames: labelling error %.2f%%, force RMS %.4g N (peak true force %.4g N)\n",
              100.0 * t.training_labelling_error, t.training_force_rms_n, t.peak_true_force_n);
  if (fem_model.known()) {
    std::printf("FEM model: %s, %zu elements, %zu nodes (the node refuses this label model with another one)\n",
                fem_model.id.c_str(), fem_model.elements, fem_model.nodes);
  }
  std::printf("wrote %s\n", a.out.c_str());
  return kExitOk;
}

struct EvaluateArgs {
  SourceArgs source;
  std::string model;
  std::string tissue;
  int hysteresis_frames = 0;
  double max_error = -1.0;
};

int run_evaluate(const EvaluateArgs& a) {
  const tl::LabelModel model = a.tissue.empty() ? tl::load_label_model(a.model) : tl::load_label_model(a.model, a.tissue);
  tl::FemModelIdentity fem_model;
  auto source = make_source(a.source, "evaluate", model.tissue, fem_model);
  if (!source) return kExitUsage;
  tl::LabellerOptions lo;
  lo.hysteresis_frames = a.hysteresis_frames;
  const auto sequences = load_sequences(*source, a.source, model.tissue, fem_model);
  if (!same_tissue(sequences, model.tissue, "evaluate")) return kExitUsage;
  // Frames tracked with another FEM model than the label model's read another force.
  for (const auto& s : sequences) {
    if (!s.fem_model.known()) continue;  // a table that does not say is taken as it is
    const std::string mismatch = tl::fem_model_mismatch(model.fem_model, s.fem_model);
    if (!mismatch.empty()) {
      std::fprintf(stderr, "tissuetrack labels evaluate: refused: %s was trained with another FEM model than %s was tracked "
                   "with: %s\n", a.model.c_str(), s.name.c_str(), mismatch.c_str());
      return kExitUsage;
    }
  }
  const tl::Evaluation e = tl::evaluate(model, lo, sequences);
  if (e.frames == 0) {
    // A labelling error of 0 % over no frames would pass any --max-error.
    std::fprintf(stderr, "tissuetrack labels evaluate: no frames to evaluate in the given %s\n",
                 a.source.frames.empty() ? "recordings" : "frames tables (only a header?)");
    return kExitFailure;
  }
  std::printf("model: %s (tissue %s, %d components, features %s), %zu recordings\n", a.model.c_str(), model.tissue.c_str(),
              model.mixture.components(), model.features.to_string().c_str(), sequences.size());
  std::printf("%s", tl::format_evaluation(e, model.thresholds).c_str());
  if (a.max_error >= 0.0 && 100.0 * e.labelling_error() > a.max_error) {
    std::fprintf(stderr, "labelling error %.2f%% is above the allowed %.2f%%\n", 100.0 * e.labelling_error(), a.max_error);
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void register_labels(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("labels", "force-label models: train from recordings with truth, evaluate");
  cmd->require_subcommand(1);

  auto train = std::make_shared<TrainArgs>();
  auto* t = cmd->add_subcommand("train", "fit a Gaussian-mixture label model for one tissue");
  t->add_option("--tissue", train->tissue, "tissue name in the tissues file (sponge, kidney, brain)")->required();
  add_source_options(t, train->source);
  t->add_option("--out", train->out, "model file to write (YAML)")->required();
  t->add_option("--tissues", train->tissues_file, "tissue thresholds file (default: the shipped config/tissues.yaml)");
  t->add_option("--features", train->features, "comma-separated features entering the model")->capture_default_str();
  t->add_option("--components", train->components, "mixture components K in total")->capture_default_str()->check(CLI::Range(1, tl::kMaxComponents));
  t->add_option("--fit", train->fit, "per_level (EM within each level) or joint (one EM, components voted to levels)")
      ->capture_default_str();
  t->add_option("--calibration", train->calibration, "force calibration: gain, affine or none")->capture_default_str();
  t->add_option("--seed", train->seed, "seed of the EM initialisation")->capture_default_str();
  t->add_option("--restarts", train->restarts, "EM restarts (best likelihood wins)")->capture_default_str()->check(CLI::Range(1, 100));
  t->callback([&action, train] { action = [train] { return run_train(*train); }; });

  auto eval = std::make_shared<EvaluateArgs>();
  auto* e = cmd->add_subcommand("evaluate", "labelling error, confusion matrix and force RMS error of a model");
  e->add_option("--model", eval->model, "label model file")->required()->check(CLI::ExistingFile);
  add_source_options(e, eval->source);
  e->add_option("--tissue", eval->tissue, "refuse the model unless it is for this tissue");
  e->add_option("--hysteresis", eval->hysteresis_frames, "hysteresis frames of the online labeller (0 = off)")
      ->capture_default_str()->check(CLI::Range(0, 1000));
  e->add_option("--max-error", eval->max_error, "exit non-zero if the labelling error exceeds this many percent");
  e->callback([&action, eval] { action = [eval] { return run_evaluate(*eval); }; });
}

}  // namespace tt::app
