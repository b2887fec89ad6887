# tissuetrack force-label model (written by `tissuetrack labels train`; do not edit by hand)
format: tissuetrack-label-model
version: 1
tissue: sponge
features: [force_n]
components: 8
thresholds:
  minimal_risk_n: 1
  potential_risk_n: 4
  risk_n: 9
standardisation:
  mean: [2.746543827235107]
  scale: [3.8233817803223351]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.93693691496648912
  offset_n: 0
fem_model:
  id: sponge
  elements: 4639
  nodes: 1021
  law: neo_hookean
  youngs_modulus_pa: 76261
  poisson_ratio: 0.29999999999999999
  density_kg_m3: 14.300000000000001
training:
  frames: 604
  level_frames:
    risk_free: 291
    minimal_risk: 155
    potential_risk: 108
    risk: 50
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 169
  mean_log_likelihood: 0.73332143249593729
  peak_true_force_n: 13.158858809697884
  training_labelling_error: 0.033112582781456956
  training_force_rms_n: 0.3892811825704901
mixture:
  - weight: 0.07788733756252339
    level: risk_free
    mean: [-0.57814092445825094]
    covariance: [0.0030179601030589]
  - weight: 0.35016858039013038
    level: risk_free
    mean: [-0.71825158579131043]
    covariance: [1.1414257274242763e-06]
  - weight: 0.016826461528070991
    level: risk_free
    mean: [-0.46868207824437669]
    covariance: [0.00037249199455031479]
  - weight: 0.036905699989473843
    level: risk_free
    mean: [-0.6905008095174141]
    covariance: [0.00036112911532382608]
  - weight: 0.051090239162359455
    level: minimal_risk
    mean: [-0.37958117150517529]
    covariance: [0.0048056508187320924]
  - weight: 0.20553227739393193
    level: minimal_risk
    mean: [-0.083637663130903428]
    covariance: [0.029732445797177317]
  - weight: 0.17880794701986755
    level: potential_risk
    mean: [0.80281080506180846]
    covariance: [0.13192798781163612]
  - weight: 0.082781456953642391
    level: risk
    mean: [2.6931496581150327]
    covariance: [0.20978995475445344]
