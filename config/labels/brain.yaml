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
  mean: [0.084741339766922469]
  scale: [0.12386426370040744]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.83123007234993151
  offset_n: 0
training:
  frames: 583
  level_frames:
    risk_free: 323
    minimal_risk: 115
    potential_risk: 86
    risk: 59
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 87
  mean_log_likelihood: -0.06252236564979681
  peak_true_force_n: 0.42214970227115622
  training_labelling_error: 0.062913907284768214
  training_force_rms_n: 0.0086370615825512014
mixture:
  - weight: 0.22194020062520245
    level: risk_free
    mean: [-0.67968938373054444]
    covariance: [1.355709219223578e-05]
  - weight: 0.061134059741775798
    level: risk_free
    mean: [-0.42141850769531775]
    covariance: [0.0037325125547102334]
  - weight: 0.052285251221978926
    level: risk_free
    mean: [-0.5575464852426536]
    covariance: [0.00070504175865947281]
  - weight: 0.21867136319663466
    level: risk_free
    mean: [-0.6321751531437062]
    covariance: [0.00054468843387393514]
  - weight: 0.11760675462978651
    level: minimal_risk
    mean: [-0.22759347400071409]
    covariance: [0.0094137935171645301]
  - weight: 0.079648819984278654
    level: minimal_risk
    mean: [0.092400437110181005]
    covariance: [0.016297519741212008]
  - weight: 0.14751286449399656
    level: potential_risk
    mean: [0.76456109803053363]
    covariance: [0.063217519009241302]
  - weight: 0.10120068610634649
    level: risk
    mean: [2.4765427888036835]
    covariance: [0.56480700461028088]
