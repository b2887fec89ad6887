# tissuetrack force-label model (written by `tissuetrack labels train`; do not edit by hand)
format: tissuetrack-label-model
version: 1
tissue: kidney
features: [force_n]
components: 8
thresholds:
  minimal_risk_n: 0.040000000000000001
  potential_risk_n: 0.14000000000000001
  risk_n: 0.28000000000000003
standardisation:
  mean: [0.1021793584339213]
  scale: [0.1316079228371988]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.89741387961922459
  offset_n: 0
fem_model:
  id: kidney
  elements: 6016
  nodes: 1367
  law: neo_hookean
  youngs_modulus_pa: 1500
  poisson_ratio: 0.45000000000000001
  density_kg_m3: 1000
training:
  frames: 604
  level_frames:
    risk_free: 304
    minimal_risk: 141
    potential_risk: 99
    risk: 60
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 109
  mean_log_likelihood: 0.52125340858513691
  peak_true_force_n: 0.44451399493941529
  training_labelling_error: 0.036423841059602648
  training_force_rms_n: 0.0069941383963270697
mixture:
  - weight: 0.098153068021368847
    level: risk_free
    mean: [-0.55518256832570778]
    covariance: [0.0063033741413790131]
  - weight: 0.33563139289414062
    level: risk_free
    mean: [-0.77610247771529528]
    covariance: [1.6111785469769596e-06]
  - weight: 0.012254352865566115
    level: risk_free
    mean: [-0.39178526741147318]
    covariance: [0.00079124343087678712]
  - weight: 0.057272444497070092
    level: risk_free
    mean: [-0.72479867796330666]
    covariance: [0.0013638789954253179]
  - weight: 0.16270534758835065
    level: minimal_risk
    mean: [-0.20905870369551224]
    covariance: [0.013026572175800815]
  - weight: 0.070738361020920876
    level: minimal_risk
    mean: [0.20968263652591634]
    covariance: [0.021604055450954084]
  - weight: 0.16390728476821192
    level: potential_risk
    mean: [0.87662936424919458]
    covariance: [0.082900983478764484]
  - weight: 0.099337748344370855
    level: risk
    mean: [2.3836429061453668]
    covariance: [0.171946960198855]
