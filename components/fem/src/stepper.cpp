#include "tissuetrack/fem/stepper.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <thread>

#include "stepper_kernels.hpp"
#include "tissuetrack/fem/modes.hpp"
#include "tissuetrack/fem/relaxation.hpp"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace tt::fem {

const char* to_string(InvalidReason reason) noexcept {
  switch (reason) {
    case InvalidReason::kNone: return "valid";
    case InvalidReason::kNotConfigured: return "not configured";
    case InvalidReason::kNotFinite: return "NaN or Inf in the state";
    case InvalidReason::kInverted: return "an element inverted (det F <= 0)";
    case InvalidReason::kEnergyGrowth: return "energy grew beyond the work supplied (unstable)";
  }
  return "unknown";
}

const char* to_string(Relaxation relaxation) noexcept {
  switch (relaxation) {
    case Relaxation::kDynamic: return "dynamic";
    case Relaxation::kQuasiStatic: return "quasi_static";
  }
  return "unknown";
}

const char* to_string(TargetStatus status) noexcept {
  switch (status) {
    case TargetStatus::kOk: return "ok";
    case TargetStatus::kBadSet: return "no such constraint set";
    case TargetStatus::kTooMany: return "more targets than the set's capacity";
    case TargetStatus::kBadNode: return "node index out of range";
    case TargetStatus::kNotFinite: return "target position is NaN or Inf";
    case TargetStatus::kConflict: return "component already prescribed by another set";
  }
  return "unknown";
}

namespace {

using detail::kElementBlock;
using detail::kNodeBlock;

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Denormal floats are flushed to zero on every thread that steps: a decaying motion would otherwise
// reach subnormal velocities and slow each step down by orders of magnitude (a real-time hazard).
// All stepping threads use the same mode, so results stay identical for any thread count.
class FlushDenormals {
 public:
  FlushDenormals() noexcept {
#if defined(__SSE__)
    saved_ = _mm_getcsr();
    _mm_setcsr(saved_ | 0x8040u);  // FTZ | DAZ
#endif
  }
  ~FlushDenormals() {
#if defined(__SSE__)
    _mm_setcsr(saved_);
#endif
  }
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;

 private:
  unsigned saved_ = 0;
};

// Per-thread arrival counters padded to their own cache lines: a barrier without read-modify-write.
struct alignas(64) Arrival {
  std::atomic<std::uint64_t> count{0};
};

struct SetEntry {
  std::int32_t node;
  std::uint8_t axes;
};

struct SetState {
  std::string name;
  std::vector<SetEntry> entries;  // capacity reserved in configure
  std::size_t count = 0;
  std::int64_t ramp_step = 0;     // steps since the targets were set
  std::int64_t ramp_len = 0;      // steps this set's ramp takes (0: none)
  Eigen::Vector3d reaction = Eigen::Vector3d::Zero();
};

}  // namespace

struct Stepper::Impl {
  // ---- model data (float32 SoA) ----
  std::int32_t n_nodes = 0;
  std::int32_t n_elements = 0;   // real elements
  std::int32_t n_padded = 0;     // multiple of kElementBlock
  std::vector<std::int32_t> node_index[4];
  std::vector<float> grad[9];
  std::vector<float> volume;
  detail::ElementArrays el{};
  // The element loop of the model's law, chosen once in configure().
  detail::ElementKernel kernel = detail::element_block;
  detail::ElementKernel kernel_stress = detail::element_block_stress;
  std::vector<float> rest[3];
  std::vector<float> inv_mass;
  std::vector<float> mass;
  std::vector<float> base_mass;  // as configured; mass = base_mass * mass_scale
  std::vector<float> node_scale;  // stiffen_masses() scratch
  double mass_scale = 1.0;        // largest node_scale applied
  std::vector<std::int32_t> gather_offset;  // sliced-ELL incidence (detail::NodeArrays)
  std::vector<std::int32_t> gather;
  std::vector<std::int32_t> gather_node;  // node summed in each gather lane
  double dt = 0.0;
  float dtf = 0.0f;

  // ---- state ----
  std::vector<float> u[3];
  std::vector<float> u4;        // the same as (x, y, z, 0) per node, read by the element loop
  std::vector<float> v[3];
  std::vector<float> f[3];      // assembled internal (restoring) node forces
  std::vector<float> corner;    // per corner forces, tile-interleaved (detail::corner_offset)
  // det F per element, double-buffered by step parity: the driver reads the buffer of step i
  // (minimum, inverted element) while the other threads already compute step i + 1.
  std::vector<float> det_f[2];
  int det_parity = 0;  // buffer of the last step taken
  std::vector<float> von_mises;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> displacements;

  // ---- constraints ----
  // Per axis, per node:
  std::vector<std::int16_t> owner[3];  // set index or -1
  std::vector<float> from[3];          // displacement at the start of the ramp
  std::vector<float> to[3];            // target displacement
  std::vector<float> last_move[3];     // |du| of the previous step (prescribed)
  std::vector<SetState> sets;
  std::vector<float> alpha;            // ramp fraction of each set for the step being taken, at set + 1
  detail::NodeArrays nodes{};
  int ramp_steps = 0;
  double ramp_full_jump_m = 0.0;
  // Steps a ramp over a largest node jump of `jump_m` takes (StepperConfig::ramp_full_jump_m).
  [[nodiscard]] std::int64_t ramp_len_for(double jump_m) const noexcept {
    if (ramp_steps <= 0) return 0;
    if (!(ramp_full_jump_m > 0.0) || !(jump_m < ramp_full_jump_m)) return ramp_steps;
    const auto len = static_cast<std::int64_t>(std::ceil(static_cast<double>(ramp_steps) * jump_m / ramp_full_jump_m));
    return std::clamp<std::int64_t>(len, 1, ramp_steps);
  }
  // Blend fraction for the step after `done` steps of a ramp of `len` steps.
  [[nodiscard]] static float ramp_alpha(std::int64_t done, std::int64_t len) noexcept {
    return len <= 0 ? 1.0f : static_cast<float>(std::min<std::int64_t>(done + 1, len)) / static_cast<float>(len);
  }
  // Set `set`'s targets blending in from the current state over `len` steps.
  void start_ramp(std::size_t set, std::int64_t len) noexcept {
    sets[set].ramp_step = 0;
    sets[set].ramp_len = len;
    alpha[set + 1] = ramp_alpha(0, len);
  }

  // ---- damping ----
  DampingKind damping = DampingKind::kMassProportional;
  float damp_keep = 1.0f;   // (1 - a dt/2) / (1 + a dt/2)
  float damp_gain = 1.0f;   // 1 / (1 + a dt/2)
  double damping_per_s = 0.0;
  double previous_kinetic = 0.0;

  // ---- convergence (error bound) ----
  Relaxation relaxation = Relaxation::kDynamic;
  double slowest_mode_rad_s = 0.0;
  double predicted_rate = 1.0;
  // The bound is taken over blocks of kBlock steps: the free displacements at the start of the
  // block, the steps taken in it, and the largest free move over the previous block.
  static constexpr int kBlock = 16;
  std::vector<float> block_u[3];
  int block_steps = 0;
  float previous_block_move = 0.0f;  // the block before the last
  float last_block_move = 0.0f;

  // ---- reductions (fixed blocks: independent of the thread count) ----
  std::int32_t n_element_blocks = 0;
  std::int32_t n_node_blocks = 0;
  std::vector<detail::BlockSums> element_sums[2];  // by step parity, as det_f
  std::vector<detail::NodeSums> node_sums;

  // ---- validity and energy ----
  StepStats stats;
  double energy_growth_factor = 2.0;
  double start_energy = 0.0;
  double work_in = 0.0;

  // ---- threads ----
  int n_threads = 1;
  std::vector<std::thread> workers;
  std::unique_ptr<Arrival[]> arrivals;
  std::atomic<std::uint64_t> job_seq{0};
  std::atomic<int> sleepers{0};  // workers blocked in job_seq.wait (the driver wakes only those)
  std::atomic<bool> quit{false};
  int job_steps = 0;     // written by the driver before job_seq is bumped
  int job_parity = 0;    // parity of the job's first step, likewise
  // Written by the driver before it arrives at a step's first barrier, read by the workers after it.
  std::atomic<bool> stop{false};

  ~Impl() { stop_workers(); }

  void stop_workers() {
    if (workers.empty()) return;
    quit.store(true, std::memory_order_release);
    job_seq.fetch_add(1, std::memory_order_acq_rel);
    job_seq.notify_all();
    for (auto& w : workers) w.join();
    workers.clear();
  }

  // Every thread bumps its own counter and waits for the others to reach the same count: no
  // read-modify-write on a shared line. Spins briefly (the partner is normally a few hundred ns
  // away), then yields, so an oversubscribed machine still makes progress.
  void barrier(int tid) noexcept {
    if (n_threads == 1) return;
    const std::uint64_t mine = arrivals[tid].count.load(std::memory_order_relaxed) + 1;
    arrivals[tid].count.store(mine, std::memory_order_release);
    for (int t = 0; t < n_threads; ++t) {
      if (t == tid) continue;
      int spins = 0;
      while (arrivals[t].count.load(std::memory_order_acquire) < mine) {
        if (++spins < 256) {
          cpu_relax();
        } else {
          std::this_thread::yield();
        }
      }
    }
  }

  static std::int32_t part_begin(std::int32_t blocks, int tid, int threads) {
    return static_cast<std::int32_t>(static_cast<std::int64_t>(blocks) * tid / threads);
  }

  void element_phase(int tid, int parity, bool stress) noexcept {
    const detail::ElementOutputs out{corner.data(), det_f[parity].data(), von_mises.data()};
    detail::BlockSums* sums = element_sums[parity].data();
    const std::int32_t b0 = part_begin(n_element_blocks, tid, n_threads);
    const std::int32_t b1 = part_begin(n_element_blocks, tid + 1, n_threads);
    for (std::int32_t b = b0; b < b1; ++b) {
      const std::int32_t begin = b * kElementBlock;
      const std::int32_t end = begin + kElementBlock;
      sums[b] = (stress ? kernel_stress : kernel)(el, u4.data(), begin, end, out);
    }
  }

  void node_phase(int tid) noexcept {
    const std::int32_t b0 = part_begin(n_node_blocks, tid, n_threads);
    const std::int32_t b1 = part_begin(n_node_blocks, tid + 1, n_threads);
    for (std::int32_t b = b0; b < b1; ++b) {
      node_sums[b] = detail::node_block(nodes, b * kNodeBlock, std::min(n_nodes, (b + 1) * kNodeBlock));
    }
  }

  // One job of n steps, run by every thread with its own tid. Two barriers per step:
  //   A: all corner forces of step i are written (the node gather may start), and the driver's
  //      bookkeeping of step i - 1 (validity, ramps, velocity resets) is done;
  //   B: all nodes are advanced (the element loop of step i + 1 may read them).
  // The driver's serial bookkeeping of step i runs after B, overlapped with the workers' element
  // loop of step i + 1: it touches only what that loop does not read (velocities, ramps, the sums
  // and det F of step i, which are double-buffered). When the bookkeeping stops the job, the workers
  // see the flag at A and drop the step they computed ahead.
  void job(int tid, int n, int parity0) noexcept {
    for (int i = 0; i < n; ++i) {
      const int parity = (parity0 + i) & 1;
      if (tid == 0) {
        if (i > 0) finish_step((parity0 + i - 1) & 1);
        stop.store(!stats.valid, std::memory_order_relaxed);
      }
      const bool stopping = tid == 0 && !stats.valid;
      if (!stopping) element_phase(tid, parity, i == n - 1);
      barrier(tid);  // A
      if (stop.load(std::memory_order_relaxed)) return;
      node_phase(tid);
      barrier(tid);  // B
    }
    if (tid == 0 && n > 0) finish_step((parity0 + n - 1) & 1);
  }

  void worker_main(int tid) noexcept {
    const FlushDenormals ftz;
    std::uint64_t seen = 0;
    for (;;) {
      // Back-to-back step_n calls (a solve, a benchmark) find the next job while spinning; an idle
      // stepper sleeps in the kernel and costs nothing.
      std::uint64_t now = job_seq.load(std::memory_order_acquire);
      for (int spins = 0; now == seen && spins < 256; ++spins) {
        cpu_relax();
        now = job_seq.load(std::memory_order_acquire);
      }
      while (now == seen) {
        sleepers.fetch_add(1, std::memory_order_seq_cst);
        job_seq.wait(seen, std::memory_order_seq_cst);
        sleepers.fetch_sub(1, std::memory_order_relaxed);
        now = job_seq.load(std::memory_order_acquire);
      }
      seen = now;
      if (quit.load(std::memory_order_acquire)) return;
      job(tid, job_steps, job_parity);
      barrier(tid);  // end of job: the driver may change shared flags again
    }
  }

  // Frees every component the set prescribes (its targets are about to be replaced).
  void release(int set) noexcept {
    SetState& st = sets[set];
    for (std::size_t i = 0; i < st.count; ++i) {
      const std::int32_t n = st.entries[i].node;
      for (int a = 0; a < 3; ++a) {
        if (owner[a][n] == set) {
          owner[a][n] = -1;
          last_move[a][n] = 0.0f;
        }
      }
    }
    st.count = 0;
  }

  // The longest way a node of the set has to go from where it is to its target, m.
  [[nodiscard]] double largest_jump_m(const SetState& st) const noexcept {
    float largest2 = 0.0f;
    for (std::size_t i = 0; i < st.count; ++i) {
      const std::int32_t n = st.entries[i].node;
      float d2 = 0.0f;
      for (int a = 0; a < 3; ++a) {
        if (!(st.entries[i].axes & (1u << a))) continue;
        const float d = to[a][n] - from[a][n];
        d2 += d * d;
      }
      largest2 = std::max(largest2, d2);
    }
    return std::sqrt(static_cast<double>(largest2));
  }

  void invalidate(InvalidReason reason, std::int32_t element) noexcept {
    stats.valid = false;
    stats.reason = reason;
    stats.reason_element = element;
  }

  // Serial part after each step (driver only): reductions in block order, validity, damping
  // resets, ramps. `parity` names the step's buffers of element sums and det F.
  void finish_step(int parity) noexcept {
    det_parity = parity;
    const detail::BlockSums* element = element_sums[parity].data();
    double energy = 0.0;
    float min_det = 3.0e38f;
    bool finite = true;
    for (std::int32_t b = 0; b < n_element_blocks; ++b) {
      energy += static_cast<double>(element[b].strain_energy);
      if (!(element[b].min_det_f >= min_det)) min_det = element[b].min_det_f;
    }
    double kinetic = 0.0, work = 0.0;
    float max_free = 0.0f, max_fixed = 0.0f, max_disp2 = 0.0f, max_du = 0.0f;
    for (std::int32_t b = 0; b < n_node_blocks; ++b) {
      const auto& s = node_sums[b];
      kinetic += 0.5 * static_cast<double>(s.mass_v2);
      work += static_cast<double>(s.work);
      max_free = std::max(max_free, s.max_free_force);
      max_fixed = std::max(max_fixed, s.max_fixed_force);
      max_disp2 = std::max(max_disp2, s.max_disp2);
      max_du = std::max(max_du, s.max_free_du);
      finite = finite && std::isfinite(s.probe) && std::isfinite(s.mass_v2) && std::isfinite(s.work);
    }
    ++stats.step;
    // Ramping: some set's targets were still blending in during this step.
    bool ramping = false, ramping_next = false;
    for (std::size_t i = 0; i < sets.size(); ++i) {
      auto& s = sets[i];
      ramping = ramping || (s.count > 0 && s.ramp_step + 1 < s.ramp_len);
      ramping_next = ramping_next || (s.count > 0 && s.ramp_step + 2 < s.ramp_len);
      ++s.ramp_step;
      alpha[i + 1] = ramp_alpha(s.ramp_step, s.ramp_len);
    }
    work_in += work;
    stats.strain_energy_j = energy;
    stats.kinetic_energy_j = kinetic;
    stats.constraint_work_j = work_in;
    stats.min_det_f = min_det;
    stats.residual = max_fixed > 0.0f ? static_cast<double>(max_free) / max_fixed
                                      : (max_free > 0.0f ? std::numeric_limits<double>::infinity() : 0.0);
    stats.max_displacement_m = std::sqrt(static_cast<double>(max_disp2));
    stats.max_free_step_m = max_du;
    update_error_bound(ramping, ramping_next);

    if (!finite || !std::isfinite(energy) || !std::isfinite(min_det)) {
      invalidate(InvalidReason::kNotFinite, -1);
      return;
    }
    if (!(min_det > 0.0f)) {
      invalidate(InvalidReason::kInverted, locate_min_det());
      return;
    }
    // Energy can only come from the constraints; the slack covers the staggered-velocity estimate
    // of kinetic energy in a stable explicit scheme (bounded, not growing).
    const double budget = energy_growth_factor * (start_energy + work_in) + 1e-30;
    if (energy + kinetic > budget) {
      invalidate(InvalidReason::kEnergyGrowth, -1);
      return;
    }
    if (damping == DampingKind::kKineticEnergyReset) {
      if (kinetic < previous_kinetic) {
        for (int a = 0; a < 3; ++a) {
          for (std::int32_t n = 0; n < n_nodes; ++n) {
            if (owner[a][n] < 0) v[a][n] = 0.0f;
          }
        }
        kinetic = 0.0;
      }
      previous_kinetic = kinetic;
    }
  }

  // Joldes et al.'s estimate of the distance to equilibrium, ||u - u*|| <= D q / (1 - q), taken
  // over blocks of kBlock steps: D the largest free move over the block, q the contraction per
  // block, the larger of the predicted rho^kBlock and the observed ratio of two blocks' moves (a
  // slower observed rate means the state left the range the prediction holds for: compression
  // softening, new targets). Per step, max|du| would be dominated by the fast modes, which
  // oscillate with a move of up to twice their amplitude every step; over a block they cancel.
  // Infinite while targets ramp in and until a whole block has passed on the current targets.
  void update_error_bound(bool ramping, bool ramping_next) noexcept {
    stats.ramping = ramping;
    if (ramping) {
      // The block starts where the targets have come in: after the last step of the ramp.
      if (ramping_next) {
        stats.error_bound_m = std::numeric_limits<double>::infinity();
        stats.convergence_rate = 1.0;
      } else {
        restart_block();
      }
      return;
    }
    if (++block_steps < kBlock) return;
    float move2 = 0.0f;
    for (std::int32_t n = 0; n < n_nodes; ++n) {
      float d2 = 0.0f;
      for (int a = 0; a < 3; ++a) {
        const float d = u[a][n] - block_u[a][n];
        block_u[a][n] = u[a][n];
        d2 += owner[a][n] < 0 ? d * d : 0.0f;
      }
      move2 = std::max(move2, d2);
    }
    const float move = std::sqrt(move2);
    const double predicted = std::pow(predicted_rate, kBlock);
    // The first block on new targets has only the prediction; the second one ratio; later ones the
    // ratio over two blocks (one block's ratio is noisy where modes oscillate at about its length).
    double q = predicted;
    if (previous_block_move > 0.0f) {
      q = std::max(q, std::min(std::sqrt(static_cast<double>(move) / previous_block_move), kMaxObservedBlockRate));
    } else if (last_block_move > 0.0f) {
      q = std::max(q, std::min(static_cast<double>(move) / last_block_move, kMaxObservedBlockRate));
    }
    previous_block_move = last_block_move;
    last_block_move = move;
    block_steps = 0;
    stats.convergence_rate = std::pow(q, 1.0 / kBlock);
    stats.error_bound_m = q < 1.0 ? kBoundSafety * static_cast<double>(move) * q / (1.0 - q)
                                  : std::numeric_limits<double>::infinity();
  }
  void restart_block() noexcept {
    for (int a = 0; a < 3; ++a) std::copy(u[a].begin(), u[a].end(), block_u[a].begin());
    block_steps = 0;
    previous_block_move = 0.0f;
    last_block_move = 0.0f;
    stats.error_bound_m = std::numeric_limits<double>::infinity();
    stats.convergence_rate = 1.0;
  }
  // The geometric tail assumes one decaying mode; the critically damped slowest mode decays as
  // (a + b n) rho^n and the largest move need not be where the largest error is, which the block
  // estimate undershot by up to 1.8x in the tests (relaxation_test). Hence the factor.
  static constexpr double kBoundSafety = 2.0;
  // An observed contraction per block above this is taken as this (0.999 per step): beyond it the
  // float32 noise floor of the moves (no real convergence left to measure) would make the bound
  // meaningless.
  static constexpr double kMaxObservedBlockRate = 0.98411;  // 0.999^16

  std::int32_t locate_min_det() const noexcept {
    std::int32_t best = -1;
    float value = 3.0e38f;
    const float* d = det_f[det_parity].data();
    for (std::int32_t e = 0; e < n_elements; ++e) {
      if (!(d[e] >= value)) {
        value = d[e];
        best = e;
        if (std::isnan(value)) break;
      }
    }
    return best;
  }

  void compute_reactions() noexcept {
    for (auto& s : sets) {
      Eigen::Vector3d r = Eigen::Vector3d::Zero();
      for (std::size_t i = 0; i < s.count; ++i) {
        const auto& en = s.entries[i];
        for (int a = 0; a < 3; ++a) {
          if (en.axes & (1u << a)) r[a] -= static_cast<double>(f[a][en.node]);
        }
      }
      s.reaction = r;
    }
  }

  void publish_outputs() noexcept {
    for (std::int32_t n = 0; n < n_nodes; ++n) {
      const Eigen::Vector3f d(u[0][n], u[1][n], u[2][n]);
      displacements[n] = d;
      positions[n] = Eigen::Vector3f(rest[0][n], rest[1][n], rest[2][n]) + d;
    }
    compute_reactions();
    stats.min_det_f_element = locate_min_det();
  }

  bool run(int n) noexcept {
    if (!stats.valid || n <= 0) return stats.valid;
    const FlushDenormals ftz;  // the caller's mode is restored on return
    const int parity0 = static_cast<int>(stats.step & 1);
    if (n_threads > 1) {
      job_steps = n;
      job_parity = parity0;
      job_seq.fetch_add(1, std::memory_order_seq_cst);
      if (sleepers.load(std::memory_order_seq_cst) > 0) job_seq.notify_all();
    }
    job(0, n, parity0);
    barrier(0);  // end of job: every worker has stopped reading this job's data
    if (stats.valid) publish_outputs();
    return stats.valid;
  }
};

Stepper::Stepper() : impl_(std::make_unique<Impl>()) {}
Stepper::~Stepper() = default;

void Stepper::configure(const Model& model, const StepperConfig& config) {
  model.material.validate();
  const auto n_nodes = model.mesh.nodes_m.size();
  const auto n_elements = model.mesh.tets.size();
  if (n_elements == 0 || model.shape_gradients_per_m.size() != n_elements ||
      model.rest_volume_m3.size() != n_elements || model.node_mass_kg.size() != n_nodes) {
    throw ModelError("stepper: model '" + model.id + "' is not built (run build_model first)");
  }
  if (n_nodes > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 3) ||
      n_elements > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 8)) {
    throw ModelError("stepper: model '" + model.id + "' is too large");
  }
  if (config.threads < 1 || config.threads > 8) {
    throw ModelError("stepper: threads must be 1..8, got " + std::to_string(config.threads));
  }
  if (config.ramp_steps < 0) throw ModelError("stepper: ramp_steps must be >= 0");
  if (!(config.ramp_full_jump_m >= 0.0) || !std::isfinite(config.ramp_full_jump_m)) {
    throw ModelError("stepper: ramp_full_jump_m must be a finite length >= 0 m");
  }
  if (config.sets.size() > 1000) throw ModelError("stepper: at most 1000 constraint sets");
  const double dt = config.time_step_s > 0.0 ? config.time_step_s : model.time_step_s;
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw ModelError("stepper: model '" + model.id + "' has no valid time step");
  }
  if (!(config.energy_growth_factor > 1.0)) {
    throw ModelError("stepper: energy_growth_factor must be > 1");
  }
  if (config.damping.mass_coefficient_per_s < 0.0) {
    throw ModelError("stepper: damping coefficient must be >= 0 1/s");
  }

  impl_ = std::make_unique<Impl>();  // stops any previous workers
  Impl& s = *impl_;
  s.n_nodes = static_cast<std::int32_t>(n_nodes);
  s.n_elements = static_cast<std::int32_t>(n_elements);
  s.n_element_blocks = (s.n_elements + kElementBlock - 1) / kElementBlock;
  s.n_padded = s.n_element_blocks * kElementBlock;
  s.n_node_blocks = (s.n_nodes + kNodeBlock - 1) / kNodeBlock;
  const auto np = static_cast<std::size_t>(s.n_padded);
  for (auto& a : s.node_index) a.assign(np, 0);
  for (auto& g : s.grad) g.assign(np, 0.0f);
  s.volume.assign(np, 0.0f);
  std::vector<std::int32_t> degree(n_nodes, 0);
  for (std::size_t e = 0; e < n_elements; ++e) {
    const auto& t = model.mesh.tets[e];
    for (int a = 0; a < 4; ++a) {
      if (t[a] < 0 || static_cast<std::size_t>(t[a]) >= n_nodes) {
        throw ModelError("stepper: element " + std::to_string(e) + " refers to a missing node");
      }
      s.node_index[a][e] = t[a];
      ++degree[t[a]];
    }
    const auto& g = model.shape_gradients_per_m[e];
    for (int a = 1; a < 4; ++a) {
      for (int k = 0; k < 3; ++k) s.grad[(a - 1) * 3 + k][e] = static_cast<float>(g(a, k));
    }
    s.volume[e] = static_cast<float>(model.rest_volume_m3[e]);
  }
  s.el.node[0] = s.node_index[0].data();
  s.el.node[1] = s.node_index[1].data();
  s.el.node[2] = s.node_index[2].data();
  s.el.node[3] = s.node_index[3].data();
  for (int i = 0; i < 9; ++i) s.el.grad[i] = s.grad[i].data();
  s.el.volume = s.volume.data();
  s.el.lambda = static_cast<float>(model.material.lame_lambda_pa());
  s.el.mu = static_cast<float>(model.material.lame_mu_pa());
  s.el.count = s.n_padded;
  const bool neo_hookean = model.material.law == Law::kNeoHookean;
  s.kernel = neo_hookean ? detail::element_block_neo_hookean : detail::element_block;
  s.kernel_stress = neo_hookean ? detail::element_block_neo_hookean_stress : detail::element_block_stress;

  // Node -> corner incidence (ascending element per node: a fixed summation order), then sliced
  // ELL per group of kTile nodes, padded with the zero corner past the last element.
  {
    std::vector<std::int32_t> offset(n_nodes + 1, 0);
    for (std::size_t n = 0; n < n_nodes; ++n) offset[n + 1] = offset[n] + degree[n];
    std::vector<std::int32_t> corners(static_cast<std::size_t>(offset[n_nodes]));
    std::vector<std::int32_t> fill(offset.begin(), offset.end() - 1);
    for (std::int32_t e = 0; e < s.n_elements; ++e) {
      for (int a = 0; a < 4; ++a) {
        const std::int32_t n = s.node_index[a][e];
        corners[fill[n]++] = detail::corner_offset(a, e);
      }
    }
    const std::int32_t zero_corner = 12 * s.n_padded;
    const std::int32_t groups = (s.n_nodes + detail::kTile - 1) / detail::kTile;
    // Lanes hold the nodes of each node block by falling degree, so a group's nodes have about the
    // same number of corners: in node order the padding added 72% to the kidney's corners (a
    // surface node has half the corners of an interior one), and the gather is most of a step. A
    // lane past the last node stands for itself (f is padded to whole groups).
    s.gather_node.resize(static_cast<std::size_t>(groups) * detail::kTile);
    std::iota(s.gather_node.begin(), s.gather_node.end(), 0);
    for (std::int32_t b = 0; b < s.n_nodes; b += kNodeBlock) {
      const auto first = s.gather_node.begin() + b;
      const auto last = s.gather_node.begin() + std::min(s.n_nodes, b + kNodeBlock);
      std::stable_sort(first, last, [&](std::int32_t x, std::int32_t y) { return degree[x] > degree[y]; });
    }
    s.gather_offset.assign(static_cast<std::size_t>(groups) + 1, 0);
    for (std::int32_t g = 0; g < groups; ++g) {
      std::int32_t width = 0;
      for (std::int32_t l = 0; l < detail::kTile; ++l) {
        const std::int32_t n = s.gather_node[g * detail::kTile + l];
        if (n < s.n_nodes) width = std::max(width, degree[n]);
      }
      s.gather_offset[g + 1] = s.gather_offset[g] + width * detail::kTile;
    }
    s.gather.assign(static_cast<std::size_t>(s.gather_offset[groups]), zero_corner);
    for (std::int32_t lane = 0; lane < s.n_nodes; ++lane) {
      const std::int32_t g = lane / detail::kTile, l = lane % detail::kTile, n = s.gather_node[lane];
      for (std::int32_t j = 0; j < degree[n]; ++j) {
        s.gather[s.gather_offset[g] + j * detail::kTile + l] = corners[offset[n] + j];
      }
    }
  }

  s.inv_mass.resize(n_nodes);
  s.mass.resize(n_nodes);
  s.base_mass.resize(n_nodes);
  s.node_scale.assign(n_nodes, 1.0f);
  s.mass_scale = 1.0;
  for (int a = 0; a < 3; ++a) s.rest[a].resize(n_nodes);
  s.relaxation = config.relaxation;
  std::vector<double> fictitious;
  if (config.relaxation == Relaxation::kQuasiStatic) {
    const QuasiStaticConfig& q = config.quasi_static;
    if (q.node_mass_kg.empty()) {
      fictitious = gershgorin_masses(model, dt, q.mass_safety);
    } else if (q.node_mass_kg.size() == n_nodes) {
      fictitious = q.node_mass_kg;
    } else {
      throw ModelError("stepper: quasi-static node_mass_kg must hold one mass per node");
    }
    double omega = q.omega_min_rad_s;
    if (!(omega > 0.0)) {
      if (!q.held_axes.empty() && q.held_axes.size() != q.held_nodes.size()) {
        throw ModelError("stepper: quasi-static held_axes must be empty or one mask per held node");
      }
      const std::vector<std::uint8_t> all(q.held_nodes.size(), kAllAxes);
      omega = quasi_static_slowest_mode(model, q.held_nodes, q.held_axes.empty() ? all : q.held_axes, fictitious);
    }
    if (!(omega > 0.0) || !std::isfinite(omega)) {
      throw ModelError("stepper: model '" + model.id + "': quasi-static relaxation needs a slowest mode: hold "
                       "some components (quasi_static.held_nodes, e.g. the support) or give omega_min_rad_s");
    }
    const TwoTermDamping d = optimal_two_term(omega, dt);
    s.slowest_mode_rad_s = omega;
    s.predicted_rate = d.rate;
    s.damp_keep = static_cast<float>(d.keep);
    s.damp_gain = static_cast<float>(d.gain);
  }
  for (std::size_t n = 0; n < n_nodes; ++n) {
    const double m = fictitious.empty() ? model.node_mass_kg[n] : fictitious[n];
    if (!(m > 0.0)) throw ModelError("stepper: node " + std::to_string(n) + " has no mass");
    s.mass[n] = static_cast<float>(m);
    s.inv_mass[n] = static_cast<float>(1.0 / m);
    s.base_mass[n] = s.mass[n];
    for (int a = 0; a < 3; ++a) s.rest[a][n] = static_cast<float>(model.mesh.nodes_m[n][a]);
  }
  s.dt = dt;
  s.dtf = static_cast<float>(dt);
  for (int a = 0; a < 3; ++a) {
    s.u[a].assign(n_nodes, 0.0f);
    s.v[a].assign(n_nodes, 0.0f);
    s.f[a].assign((n_nodes + detail::kTile - 1) / detail::kTile * detail::kTile, 0.0f);
  }
  s.u4.assign(4 * n_nodes, 0.0f);
  for (auto& b : s.block_u) b.assign(n_nodes, 0.0f);
  s.corner.assign(12 * np + 3 * detail::kTile, 0.0f);  // + the zero corner for padding
  for (auto& d : s.det_f) d.assign(np, 1.0f);
  s.von_mises.assign(np, 0.0f);
  s.positions.resize(n_nodes);
  s.displacements.assign(n_nodes, Eigen::Vector3f::Zero());
  for (std::size_t n = 0; n < n_nodes; ++n) {
    s.positions[n] = model.mesh.nodes_m[n].cast<float>();
  }
  for (int a = 0; a < 3; ++a) {
    s.owner[a].assign(n_nodes, -1);
    s.from[a].assign(n_nodes, 0.0f);
    s.to[a].assign(n_nodes, 0.0f);
    s.last_move[a].assign(n_nodes, 0.0f);
  }
  s.sets.resize(config.sets.size());
  s.alpha.assign(config.sets.size() + 1, 1.0f);
  for (std::size_t i = 0; i < config.sets.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (config.sets[j].name == config.sets[i].name) {
        throw ModelError("stepper: constraint set '" + config.sets[i].name + "' defined twice");
      }
    }
    s.sets[i].name = config.sets[i].name;
    s.sets[i].entries.resize(std::min(config.sets[i].capacity, n_nodes));
  }
  s.ramp_steps = config.ramp_steps;
  s.ramp_full_jump_m = config.ramp_full_jump_m;
  for (auto& st : s.sets) st.ramp_len = s.ramp_steps;
  s.damping = config.damping.kind;
  double alpha = config.damping.mass_coefficient_per_s;
  if (alpha == 0.0) {
    // Twice the estimated lowest angular frequency (a shear mode over the longest extent, pi/2 c_s /
    // L): critical damping of the slowest mode, the one that limits settling (decision 0201).
    const double c_shear = std::sqrt(model.material.lame_mu_pa() / model.material.density_kg_m3);
    const double extent = model.bounds_m.isEmpty() ? 0.0 : model.bounds_m.sizes().maxCoeff();
    alpha = extent > 0.0 ? M_PI * c_shear / extent : 0.0;
  }
  if (s.relaxation == Relaxation::kDynamic) {
    s.damping_per_s = alpha;
    const double half = 0.5 * alpha * dt;
    s.damp_keep = static_cast<float>((1.0 - half) / (1.0 + half));
    s.damp_gain = static_cast<float>(1.0 / (1.0 + half));
    // A mass-proportional coefficient critical for the slowest mode decays it at about sqrt(keep)
    // per step, the rate of the equivalent two-term iteration; 0.5 alpha is the mode it is critical for.
    s.slowest_mode_rad_s = 0.5 * alpha;
    s.predicted_rate = s.damping == DampingKind::kKineticEnergyReset ? 1.0 : std::sqrt(static_cast<double>(s.damp_keep));
  }
  s.energy_growth_factor = config.energy_growth_factor;
  for (auto& e : s.element_sums) {
    e.assign(static_cast<std::size_t>(s.n_element_blocks), detail::BlockSums{0.0f, 1.0f});
  }
  s.node_sums.assign(static_cast<std::size_t>(s.n_node_blocks), detail::NodeSums{});
  auto& nd = s.nodes;
  nd.gather_offset = s.gather_offset.data();
  nd.gather = s.gather.data();
  nd.gather_node = s.gather_node.data();
  nd.corner = s.corner.data();
  for (int a = 0; a < 3; ++a) {
    nd.f[a] = s.f[a].data();
    nd.u[a] = s.u[a].data();
    nd.u4 = s.u4.data();
    nd.v[a] = s.v[a].data();
    nd.owner[a] = s.owner[a].data();
    nd.from[a] = s.from[a].data();
    nd.to[a] = s.to[a].data();
    nd.last_move[a] = s.last_move[a].data();
  }
  nd.mass = s.mass.data();
  nd.inv_mass = s.inv_mass.data();
  nd.alpha = s.alpha.data();
  const bool reset_damping = s.damping == DampingKind::kKineticEnergyReset;
  nd.keep = reset_damping ? 1.0f : s.damp_keep;
  nd.gain = reset_damping ? 1.0f : s.damp_gain;
  nd.dt = s.dtf;
  nd.inv_dt = 1.0f / s.dtf;
  nd.hw_gather = detail::cpu_has_hw_gather();
  s.stats = StepStats{};
  s.stats.valid = true;
  s.stats.reason = InvalidReason::kNone;

  s.n_threads = config.threads;
  s.arrivals = std::make_unique<Arrival[]>(static_cast<std::size_t>(s.n_threads));
  for (int t = 1; t < s.n_threads; ++t) {
    s.workers.emplace_back([&s, t, start = config.on_worker_start] {
      if (start) start(t);
      s.worker_main(t);
    });
  }
}

int Stepper::set_index(std::string_view name) const {
  for (std::size_t i = 0; i < impl_->sets.size(); ++i) {
    if (impl_->sets[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::size_t Stepper::node_count() const noexcept { return static_cast<std::size_t>(impl_->n_nodes); }
std::size_t Stepper::element_count() const noexcept {
  return static_cast<std::size_t>(impl_->n_elements);
}
double Stepper::time_step_s() const noexcept { return impl_->dt; }
double Stepper::damping_per_s() const noexcept { return impl_->damping_per_s; }
Relaxation Stepper::relaxation() const noexcept { return impl_->relaxation; }
double Stepper::slowest_mode_rad_s() const noexcept { return impl_->slowest_mode_rad_s; }
double Stepper::predicted_rate() const noexcept { return impl_->predicted_rate; }
std::span<const float> Stepper::node_masses_kg() const noexcept { return impl_->mass; }
int Stepper::threads() const noexcept { return impl_->n_threads; }

TargetStatus Stepper::set_targets(int set, std::span<const NodeTarget> targets) noexcept {
  Impl& s = *impl_;
  if (set < 0 || static_cast<std::size_t>(set) >= s.sets.size()) return TargetStatus::kBadSet;
  SetState& st = s.sets[set];
  if (targets.size() > st.entries.size()) return TargetStatus::kTooMany;
  const auto me = static_cast<std::int16_t>(set);
  for (const auto& t : targets) {
    if (t.node < 0 || t.node >= s.n_nodes) return TargetStatus::kBadNode;
    if (!t.position_m.allFinite()) return TargetStatus::kNotFinite;
    for (int a = 0; a < 3; ++a) {
      const std::int16_t o = s.owner[a][t.node];
      if ((t.axes & (1u << a)) && o >= 0 && o != me) return TargetStatus::kConflict;
    }
  }
  s.release(set);
  for (const auto& t : targets) {
    const std::uint8_t axes = t.axes & kAllAxes;
    for (int a = 0; a < 3; ++a) {
      if (!(axes & (1u << a))) continue;
      s.owner[a][t.node] = me;
      s.from[a][t.node] = s.u[a][t.node];
      s.to[a][t.node] = t.position_m[a] - s.rest[a][t.node];
    }
    st.entries[st.count++] = SetEntry{t.node, axes};
  }
  s.start_ramp(static_cast<std::size_t>(set), s.ramp_len_for(s.largest_jump_m(st)));
  s.restart_block();  // the bound so far was for the old targets
  return TargetStatus::kOk;
}

TargetStatus Stepper::fix_at_rest(int set, std::span<const std::int32_t> nodes,
                                  std::uint8_t axes) noexcept {
  Impl& s = *impl_;
  if (set < 0 || static_cast<std::size_t>(set) >= s.sets.size()) return TargetStatus::kBadSet;
  if (nodes.size() > s.sets[set].entries.size()) return TargetStatus::kTooMany;
  // Build the targets in the set's own entry storage order: validate first, as set_targets does.
  for (const auto n : nodes) {
    if (n < 0 || n >= s.n_nodes) return TargetStatus::kBadNode;
  }
  for (const auto n : nodes) {
    for (int a = 0; a < 3; ++a) {
      const std::int16_t o = s.owner[a][n];
      if ((axes & (1u << a)) && o >= 0 && o != set) return TargetStatus::kConflict;
    }
  }
  s.release(set);
  SetState& st = s.sets[set];
  for (const auto n : nodes) {
    const std::uint8_t m = axes & kAllAxes;
    for (int a = 0; a < 3; ++a) {
      if (!(m & (1u << a))) continue;
      s.owner[a][n] = static_cast<std::int16_t>(set);
      s.from[a][n] = s.u[a][n];
      s.to[a][n] = 0.0f;
    }
    st.entries[st.count++] = SetEntry{n, m};
  }
  s.start_ramp(static_cast<std::size_t>(set), s.ramp_len_for(s.largest_jump_m(st)));
  s.restart_block();
  return TargetStatus::kOk;
}

bool Stepper::step_n(int n) noexcept { return impl_->run(n); }

double Stepper::stiffen_masses(double det_ref, double exponent, double max_scale) noexcept {
  Impl& s = *impl_;
  if (s.n_nodes == 0 || s.relaxation != Relaxation::kQuasiStatic || !(det_ref > 0.0) || !(exponent >= 0.0) ||
      !(max_scale >= 1.0)) {
    return s.mass_scale;
  }
  std::fill(s.node_scale.begin(), s.node_scale.end(), 1.0f);
  const float* det = s.det_f[s.det_parity].data();
  const auto ref = static_cast<float>(det_ref);
  for (std::int32_t e = 0; e < s.n_elements; ++e) {
    const float j = det[e];
    if (!(j < ref)) continue;
    const float f = j > 0.0f ? std::min(static_cast<float>(max_scale), std::pow(ref / j, static_cast<float>(exponent)))
                             : static_cast<float>(max_scale);
    for (int a = 0; a < 4; ++a) {
      float& k = s.node_scale[static_cast<std::size_t>(s.node_index[a][e])];
      k = std::max(k, f);
    }
  }
  float largest = 1.0f;
  for (std::size_t n = 0; n < s.node_scale.size(); ++n) {
    const float m = s.base_mass[n] * s.node_scale[n];
    largest = std::max(largest, s.node_scale[n]);
    if (m == s.mass[n]) continue;
    // The kinetic energy must never grow by it: a node made heavier keeps its momentum (slows
    // down), one made lighter keeps its velocity. Momentum kept there too would multiply the
    // energy of a decompressing node by the mass ratio (up to max_scale), which the energy check
    // rightly reports as unstable.
    const float keep = std::min(1.0f, s.mass[n] / m);
    for (int ax = 0; ax < 3; ++ax) s.v[ax][n] *= keep;
    s.mass[n] = m;
    s.inv_mass[n] = 1.0f / m;
  }
  s.mass_scale = largest;
  return largest;
}

double Stepper::mass_scale() const noexcept { return impl_->mass_scale; }

void Stepper::reset() noexcept {
  Impl& s = *impl_;
  if (s.n_nodes == 0) return;
  std::copy(s.base_mass.begin(), s.base_mass.end(), s.mass.begin());
  for (std::size_t n = 0; n < s.mass.size(); ++n) s.inv_mass[n] = 1.0f / s.mass[n];
  s.mass_scale = 1.0;
  for (int a = 0; a < 3; ++a) {
    std::fill(s.u[a].begin(), s.u[a].end(), 0.0f);
    std::fill(s.u4.begin(), s.u4.end(), 0.0f);
    std::fill(s.v[a].begin(), s.v[a].end(), 0.0f);
    std::fill(s.f[a].begin(), s.f[a].end(), 0.0f);
    std::fill(s.from[a].begin(), s.from[a].end(), 0.0f);
    std::fill(s.last_move[a].begin(), s.last_move[a].end(), 0.0f);
  }
  for (std::size_t i = 0; i < s.sets.size(); ++i) {
    s.start_ramp(i, s.ramp_steps);
    s.sets[i].reaction.setZero();
  }
  for (auto& d : s.det_f) std::fill(d.begin(), d.end(), 1.0f);
  std::fill(s.von_mises.begin(), s.von_mises.end(), 0.0f);
  s.previous_kinetic = 0.0;
  s.restart_block();
  s.work_in = 0.0;
  s.start_energy = 0.0;
  s.stats = StepStats{};
  s.stats.valid = true;
  s.stats.reason = InvalidReason::kNone;
  s.publish_outputs();
}

SavedState Stepper::make_saved_state() const {
  const Impl& s = *impl_;
  SavedState out;
  for (int a = 0; a < 3; ++a) {
    out.u[a].assign(static_cast<std::size_t>(s.n_nodes), 0.0f);
    out.f[a].assign(s.f[a].size(), 0.0f);  // padded to whole tiles, as the stepper's
  }
  out.det_f.assign(s.det_f[0].size(), 1.0f);
  out.von_mises.assign(s.von_mises.size(), 0.0f);
  return out;
}

void Stepper::save_state(SavedState& out) const noexcept {
  const Impl& s = *impl_;
  out.present = false;
  if (!s.stats.valid || out.u[0].size() != s.u[0].size() || out.f[0].size() != s.f[0].size() ||
      out.det_f.size() != s.det_f[0].size() || out.von_mises.size() != s.von_mises.size()) {
    return;
  }
  for (int a = 0; a < 3; ++a) {
    std::copy(s.u[a].begin(), s.u[a].end(), out.u[a].begin());
    std::copy(s.f[a].begin(), s.f[a].end(), out.f[a].begin());
  }
  std::copy(s.det_f[s.det_parity].begin(), s.det_f[s.det_parity].end(), out.det_f.begin());
  std::copy(s.von_mises.begin(), s.von_mises.end(), out.von_mises.begin());
  out.stats = s.stats;
  out.present = true;
}

bool Stepper::restore_state(const SavedState& in) noexcept {
  Impl& s = *impl_;
  if (!in.present || s.n_nodes == 0 || in.u[0].size() != s.u[0].size() || in.f[0].size() != s.f[0].size() ||
      in.det_f.size() != s.det_f[0].size() || in.von_mises.size() != s.von_mises.size()) {
    return false;
  }
  for (int a = 0; a < 3; ++a) {
    std::copy(in.u[a].begin(), in.u[a].end(), s.u[a].begin());
    std::copy(in.f[a].begin(), in.f[a].end(), s.f[a].begin());
    std::copy(in.u[a].begin(), in.u[a].end(), s.from[a].begin());
    std::fill(s.v[a].begin(), s.v[a].end(), 0.0f);
    std::fill(s.last_move[a].begin(), s.last_move[a].end(), 0.0f);
  }
  for (std::int32_t n = 0; n < s.n_nodes; ++n) {
    for (int a = 0; a < 3; ++a) s.u4[4 * static_cast<std::size_t>(n) + a] = s.u[a][n];
    s.u4[4 * static_cast<std::size_t>(n) + 3] = 0.0f;
  }
  for (std::size_t i = 0; i < s.sets.size(); ++i) {
    s.start_ramp(i, s.ramp_steps);
  }
  for (auto& d : s.det_f) std::copy(in.det_f.begin(), in.det_f.end(), d.begin());
  std::copy(in.von_mises.begin(), in.von_mises.end(), s.von_mises.begin());
  s.previous_kinetic = 0.0;
  s.work_in = 0.0;
  s.start_energy = in.stats.strain_energy_j;
  s.stats = in.stats;
  s.stats.kinetic_energy_j = 0.0;
  s.stats.constraint_work_j = 0.0;
  s.stats.valid = true;
  s.stats.reason = InvalidReason::kNone;
  s.restart_block();  // the bound is for the targets to come
  s.stats.ramping = false;
  s.publish_outputs();
  return true;
}

void Stepper::add_velocity(std::int32_t node, const Eigen::Vector3f& dv) noexcept {
  Impl& s = *impl_;
  if (node < 0 || node >= s.n_nodes) return;
  double added = 0.0;
  for (int a = 0; a < 3; ++a) {
    const float before = s.v[a][node];
    s.v[a][node] += dv[a];
    added += 0.5 * s.mass[node] * (static_cast<double>(s.v[a][node]) * s.v[a][node] -
                                   static_cast<double>(before) * before);
  }
  // An impulse is energy supplied from outside, not instability.
  s.start_energy += std::fabs(added);
}

const StepStats& Stepper::stats() const noexcept { return impl_->stats; }

int Stepper::steps_to_error_bound() const noexcept {
  const Impl& s = *impl_;
  // A step with ramp_step r ramps while r + 1 < ramp_len; the block starts after the last of them.
  std::int64_t ramping = 0;
  for (const auto& set : s.sets) {
    if (set.count > 0) ramping = std::max(ramping, set.ramp_len - 1 - set.ramp_step);
  }
  if (ramping > 0) return static_cast<int>(std::min<std::int64_t>(ramping + Impl::kBlock, 1 << 30));
  return std::max(1, Impl::kBlock - s.block_steps);
}

std::span<const Eigen::Vector3f> Stepper::positions_m() const noexcept {
  if (!impl_->stats.valid) return {};
  return impl_->positions;
}

std::span<const Eigen::Vector3f> Stepper::displacements_m() const noexcept {
  if (!impl_->stats.valid) return {};
  return impl_->displacements;
}

std::span<const float> Stepper::von_mises_pa() const noexcept {
  if (!impl_->stats.valid) return {};
  return std::span<const float>(impl_->von_mises.data(), static_cast<std::size_t>(impl_->n_elements));
}

Eigen::Vector3d Stepper::reaction_n(int set) const noexcept {
  if (!impl_->stats.valid || set < 0 || static_cast<std::size_t>(set) >= impl_->sets.size()) {
    return Eigen::Vector3d::Zero();
  }
  return impl_->sets[set].reaction;
}

std::string Stepper::describe_invalid() const {
  const auto& st = impl_->stats;
  if (st.valid) return "";
  std::ostringstream os;
  os << to_string(st.reason) << " at step " << st.step;
  if (st.reason == InvalidReason::kInverted && st.reason_element >= 0) {
    os << ": element " << st.reason_element << " has det F = " << impl_->det_f[impl_->det_parity][st.reason_element];
  }
  if (st.reason == InvalidReason::kEnergyGrowth) {
    os << ": strain " << st.strain_energy_j << " J + kinetic " << st.kinetic_energy_j
       << " J against " << st.constraint_work_j << " J supplied by the constraints";
  }
  return os.str();
}

}  // namespace tt::fem
