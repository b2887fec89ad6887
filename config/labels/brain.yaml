# tissuetrack force-label model (written by `tissuetrack labels train`; do not edit by hand)
format: tissuetrack-label-model
version: 1
tissue: brain
features: [force_n]
components: 8
thresholds:
  minimal_risk_n: 0.029999999999999999
  potential_risk_n: 0.10000000000000001
  risk_n: 0.20000000000000001
standardisation:
  mean: [0.092666717113336655]
  scale: [0.13165110935411636]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.83430679811168051
  offset_n: 0
fem_model:
  id: brain
  elements: 5871
  nodes: 1417
  law: neo_hookean
  youngs_modulus_pa: 1085
  poisson_ratio: 0.47999999999999998
  density_kg_m3: 1000
training:
  frames: 602
  level_frames:
    risk_free: 323
    minimal_risk: 116
    potential_risk: 90
    risk: 73
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 73
  mean_log_likelihood: -0.096636362475830337
  peak_true_force_n: 0.42214970227115622
  training_labelling_error: 0.034768211920529798
  training_force_rms_n: 0.0087319577295358209
mixture:
  - weight: 0.21129972074430442
    level: risk_free
    mean: [-0.6989570131388394]
    covariance: [1.2707666183667103e-05]
  - weight: 0.057122880657033283
    level: risk_free
    mean: [-0.45282077314782238]
    covariance: [0.0029898151584689002]
  - weight: 0.21300024732900441
    level: risk_free
    mean: [-0.65523875493310246]
    covariance: [0.00046268938819806312]
  - weight: 0.055122001767996816
    level: risk_free
    mean: [-0.58317696344986891]
    covariance: [0.00064748996398228116]
  - weight: 0.11246933594499119
    level: minimal_risk
    mean: [-0.27740916644382385]
    covariance: [0.0081243438703365919]
  - weight: 0.080221693955341053
    level: minimal_risk
    mean: [0.02172008858237336]
    covariance: [0.014446894677071179]
  - weight: 0.14950166112956811
    level: potential_risk
    mean: [0.65127492340167636]
    covariance: [0.057863877564969586]
  - weight: 0.1212624584717608
    level: risk
    mean: [2.2872591416473469]
    covariance: [0.47282554384453751]
