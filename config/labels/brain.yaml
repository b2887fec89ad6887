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
  mean: [0.092159087513482563]
  scale: [0.13131335845080799]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.83415119769138213
  offset_n: 0
training:
  frames: 601
  level_frames:
    risk_free: 323
    minimal_risk: 116
    potential_risk: 90
    risk: 72
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 89
  mean_log_likelihood: -0.083792314795163053
  peak_true_force_n: 0.42214970227115622
  training_labelling_error: 0.036423841059602648
  training_force_rms_n: 0.0086980827240345556
mixture:
  - weight: 0.059701064872986771
    level: risk_free
    mean: [-0.45522428992694242]
    covariance: [0.0033788274795127143]
  - weight: 0.21545267647153984
    level: risk_free
    mean: [-0.69761054408425083]
    covariance: [1.2211549735807822e-05]
  - weight: 0.21154973829826457
    level: risk_free
    mean: [-0.65287760948098961]
    covariance: [0.0004816560086623431]
  - weight: 0.05073412435055321
    level: risk_free
    mean: [-0.58283599452905532]
    covariance: [0.00062963908671852297]
  - weight: 0.11241920754825464
    level: minimal_risk
    mean: [-0.27288823642753357]
    covariance: [0.0083997270638494492]
  - weight: 0.080592439706321059
    level: minimal_risk
    mean: [0.024686784270113775]
    covariance: [0.015015137363408189]
  - weight: 0.14975041597337771
    level: potential_risk
    mean: [0.65788194708476011]
    covariance: [0.057632913243355122]
  - weight: 0.11980033277870217
    level: risk
    mean: [2.2982858600084293]
    covariance: [0.48591752613541211]
