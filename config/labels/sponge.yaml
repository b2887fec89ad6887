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
  mean: [2.7639503741927491]
  scale: [3.8078268306583194]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.93563160616322316
  offset_n: 0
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
  iterations: 39
  mean_log_likelihood: 0.71869630721420652
  peak_true_force_n: 13.158858809697884
  training_labelling_error: 0.046357615894039736
  training_force_rms_n: 0.47503154761372923
mixture:
  - weight: 0.35913677652358039
    level: risk_free
    mean: [-0.72569499715929364]
    covariance: [1.289400019021859e-06]
  - weight: 0.030431100958284215
    level: risk_free
    mean: [-0.45390982079549747]
    covariance: [0.0012200974849299402]
  - weight: 0.037720426579694787
    level: risk_free
    mean: [-0.56955045961077011]
    covariance: [0.0006729799819079577]
  - weight: 0.054499775408639317
    level: risk_free
    mean: [-0.67013881265653341]
    covariance: [0.0011049979886835289]
  - weight: 0.16191294574782444
    level: minimal_risk
    mean: [-0.25347723113654963]
    covariance: [0.021049643953379039]
  - weight: 0.094709570808466925
    level: minimal_risk
    mean: [0.058668886063843642]
    covariance: [0.02608330605208577]
  - weight: 0.17880794701986755
    level: potential_risk
    mean: [0.83827341518131693]
    covariance: [0.13693878072283314]
  - weight: 0.082781456953642391
    level: risk
    mean: [2.6338945755187044]
    covariance: [0.32293786813107844]
