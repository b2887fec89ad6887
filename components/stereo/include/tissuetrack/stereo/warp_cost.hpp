#pragma once
// The energy of seed 001, eq. 3, on a B-spline lattice, with analytic derivatives:
//
//   E(P) = sum_p rho_c(I_mov(W(p; P)) - I_ref(p))        Tukey-robust intensity term
//        + gamma * int_ROI |grad Phi|^2                    first-order smoothness
//        + sum_q a_q * delta(det J(q; P))                  Jacobian-determinant penalty
//
//   delta(J) = phi * |J - 1|_eps + kappa * [s > 0] s^2 / J,  s = |J - 1|_eps - tau,
//   |z|_eps = sqrt(z^2 + eps^2) - eps; delta = +inf for J <= 0 once s > 0 (a barrier).
//
// Two warps share the lattice and this code:
//   stereo:   one control value per lattice point, the disparity d (px); W(x, y) = (x - d, y) on
//             rectified images, reference = left, moving = right; det J = 1 - dd/dx.
//   temporal: two values (u, v) (px); W(x, y) = (x + u, y + v), reference = left at t0, moving =
//             left at t; det J = (1 + u_x)(1 + v_y) - u_y v_x.
// q runs over the knots and `penalty_subdivision - 1` points between them per cell side;
// a_q is the area each stands for. Images are single-channel on a 0..255 scale. Every term is an
// integral in the current pyramid level's pixels, so the terms keep their balance across levels
// (decision 0602 gives the parameter values and the reasons).
//
// configure() allocates; set_params, set_images, set_level, evaluate, det_j_range do not.
// set_images throws std::invalid_argument on images that do not match the configuration.
#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "tissuetrack/stereo/bspline_lattice.hpp"
#include "tissuetrack/stereo/lm_solver.hpp"

namespace tt::rt {
class ForkJoin;
}

namespace tt::stereo {

enum class WarpKind { kStereo, kTemporal };
[[nodiscard]] constexpr int dims_of(WarpKind k) noexcept { return k == WarpKind::kStereo ? 1 : 2; }

struct CostParams {
  double tukey_c = 40.0;           // grey levels: residuals beyond this have no influence
  double gamma = 2.0;              // smoothness weight (grey^2)
  double phi = 0.07;               // weight of |det J - 1| (grey^2 per px^2), as in the seed
  double tau = 0.5;                // barrier margin on |det J - 1|
  double barrier_weight = 1.0e4;   // kappa (grey^2 per px^2); 0 turns the barrier off
  double abs_smoothing = 0.02;     // eps of the smooth |.|
  int penalty_subdivision = 2;     // penalty points per cell side
  void validate() const;           // throws std::invalid_argument naming the field
};

// Which terms an evaluation includes (the derivative tests take them one at a time).
enum Term : unsigned { kTermData = 1U, kTermSmooth = 2U, kTermPenalty = 4U, kTermAll = 7U };

struct EnergyTerms {
  double data = 0.0;
  double smooth = 0.0;
  double penalty = 0.0;
  int pixels = 0;  // reference pixels that took part (in the ROI, not excluded, inside the moving image)
  [[nodiscard]] double total() const noexcept { return data + smooth + penalty; }
};

class WarpCost {
 public:
  // finest_stride: the data term samples every finest_stride-th pixel and row at full resolution
  // (each sample weighted by the area it stands for); coarser levels use every pixel.
  // threads: the data term runs on this many threads (the caller and threads - 1 workers started
  // here); the energy and derivatives are the same for any count.
  // Throws std::invalid_argument for an ROI outside the image, levels < 1 or too many for the
  // ROI, a stride outside [1, 4], threads outside [1, 8], or invalid params.
  void configure(WarpKind kind, cv::Size image_size, const BsplineLattice& lattice, int levels,
                 const CostParams& params, int finest_stride = 1, int threads = 1);
  WarpCost();
  ~WarpCost();
  WarpCost(WarpCost&&) noexcept;  // the worker team moves with it (its threads never see the cost)
  WarpCost& operator=(WarpCost&&) noexcept;
  void set_params(const CostParams& params);  // validates; no allocation

  [[nodiscard]] WarpKind kind() const noexcept { return kind_; }
  [[nodiscard]] int dims() const noexcept { return dims_; }
  [[nodiscard]] int levels() const noexcept { return static_cast<int>(levels_.size()); }
  [[nodiscard]] int num_params() const noexcept { return lattice_.num_controls() * dims_; }
  [[nodiscard]] int band() const noexcept { return band_; }
  [[nodiscard]] const CostParams& params() const noexcept { return params_; }
  [[nodiscard]] const BsplineLattice& lattice() const noexcept { return lattice_; }
  [[nodiscard]] int penalty_points() const noexcept { return nqx_ * nqy_; }

  // Copies the images into the pyramid. Images: CV_8UC1 or CV_32FC1 of the configured size;
  // masks: empty or CV_8UC1 of that size, nonzero = excluded (e.g. the tool's silhouette).
  // levels_needed (1..levels()) builds only the finest levels, for a solve that will not visit the
  // coarser ones (a warm start); 0 builds all. Evaluating a level that was not built uses the
  // images of an earlier call.
  void set_images(const cv::Mat& reference, const cv::Mat& moving, const cv::Mat& exclude_reference = cv::Mat(),
                  const cv::Mat& exclude_moving = cv::Mat(), int levels_needed = 0);
  void set_level(int level) noexcept { level_ = level; }
  [[nodiscard]] int level() const noexcept { return level_; }

  // Energy at controls x (px of the current level). With h / g, also writes the gradient and the
  // Gauss-Newton Hessian of the chosen terms over their contents.
  EnergyTerms evaluate(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g,
                       unsigned terms = kTermAll) noexcept;
  // det J at penalty point q, and its smallest and largest value over all of them.
  [[nodiscard]] double det_j(const Eigen::VectorXd& x, int q) const noexcept;
  void det_j_range(const Eigen::VectorXd& x, double& min_det, double& max_det) const noexcept;

 private:
  struct Level {
    cv::Mat ref, mov, tmp;     // CV_32F
    cv::Mat ex_ref, ex_mov;    // CV_8U, nonzero = excluded
    double s = 1.0;            // lattice spacing in this level's px
    int col0 = 0, col1 = 0, row0 = 0, row1 = 0;  // ROI pixels [col0, col1) x [row0, row1)
    int stride = 1, ncols = 0, nrows = 0;        // sampled: col0 + i * stride, i < ncols
    std::vector<int> col_cell, row_cell;
    std::vector<double> col_w, col_ww, row_w, row_ww;  // 4 weights and their 10 distinct products
    std::vector<int> chunk_first;  // sampled rows of lattice cell row c: [chunk_first[c], chunk_first[c + 1])
  };
  template <int D>
  void cell_row_task(const Eigen::VectorXd& x, bool derivs, unsigned terms, int chunk, int thread) noexcept;
  template <int D>
  EnergyTerms evaluate_impl(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g, unsigned terms) noexcept;
  template <int D>
  double jacobian_at(const Eigen::VectorXd& x, int q, double* dj) const noexcept;
  void build_tables();
  void build_smoothness();

  WarpKind kind_ = WarpKind::kStereo;
  int dims_ = 1;
  cv::Size size_{};
  BsplineLattice lattice_{};
  CostParams params_{};
  std::vector<Level> levels_;
  int level_ = 0;
  int finest_stride_ = 1;
  bool has_ex_ref_ = false, has_ex_mov_ = false;

  int band_ = 0;
  int local_ = 16;   // unknowns per cell: 16 * dims
  int pairs_ = 0;    // local upper-triangle pairs
  static constexpr int kChannels = 3;  // xx, xy, yy intensity-gradient products (stereo uses xx)
  std::vector<int> pair_l1_, pair_l2_, pair_acc_;  // local pair -> its two unknowns, its cell_acc_ slot
  std::vector<int> cell_globals_;   // cell * local_ + l -> unknown index
  std::vector<int> scatter_;        // cell * pairs_ + p -> offset into the band storage
  std::vector<double> local_h_;     // cell * pairs_ + p
  std::vector<double> cell_acc_;    // cell * 300 + channel * 100 + x-product * 10 + y-product
  std::unique_ptr<rt::ForkJoin> team_;
  // Per thread: controls combined along the current row (dims * controls_x), and per cell column
  // the channel sums of that row.
  std::vector<double> row_t_, row_s_, row_q_;
  std::size_t row_t_size_ = 0, row_s_size_ = 0, row_q_size_ = 0;
  // Per cell row (data-term task): its gradient, energy and pixel count, summed in row order.
  Eigen::MatrixXd chunk_g_;
  std::vector<double> chunk_data_, chunk_penalty_;
  std::vector<int> chunk_pixels_;
  BandMatrix smooth_;               // K of int |grad Phi|^2 (one component)
  Eigen::VectorXd kx_;
  int nqx_ = 0, nqy_ = 0;
  std::vector<int> qx_cell_, qy_cell_;
  std::vector<int> q_chunk_first_;   // penalty rows of cell row c: [q_chunk_first_[c], q_chunk_first_[c + 1])
  std::vector<double> qx_w_, qy_w_;  // 4 weights then 4 derivatives (lattice units) per point
};

}  // namespace tt::stereo
