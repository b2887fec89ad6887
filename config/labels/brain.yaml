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
  mean: [0.093406479530968062]
  scale: [0.13321651327531664]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.8332010522519504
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
  frames: 604
  level_frames:
    risk_free: 323
    minimal_risk: 116
    potential_risk: 90
    risk: 75
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 256
  mean_log_likelihood: -0.10203311687018925
  peak_true_force_n: 0.42214970227115622
  training_labelling_error: 0.019867549668874173
  training_force_rms_n: 0.0070005552129674227
mixture:
  - weight: 0.074385247352778752
    level: risk_free
    mean: [-0.48809450193846321]
    covariance: [0.0026682887644757596]
  - weight: 0.21351498498199797
    level: risk_free
    mean: [-0.69612476090171416]
    covariance: [1.2987717610038955e-05]
  - weight: 0.18529669384440395
    level: risk_free
    mean: [-0.65381795639034834]
    covariance: [0.00041675575364059355]
  - weight: 0.061571285741349145
    level: risk_free
    mean: [-0.60445546130336281]
    covariance: [0.00094717704916999663]
  - weight: 0.061660409718580417
    level: minimal_risk
    mean: [-0.32121561277500993]
    covariance: [0.0027569117372185656]
  - weight: 0.13039257041386992
    level: minimal_risk
    mean: [-0.09293368392293172]
    covariance: [0.020179295518528855]
  - weight: 0.1490066225165563
    level: potential_risk
    mean: [0.62385089043485031]
    covariance: [0.052450981185264499]
  - weight: 0.12417218543046357
    level: risk
    mean: [2.2732445019718055]
    covariance: [0.47510918545545433]
