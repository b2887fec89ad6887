# tissuetrack force-label model (written by `tissuetrack labels train`; do not edit by hand)
format: tissuetrack-label-model
version: 1
tissue: brain
features: [force_n]
components: 9
thresholds:
  minimal_risk_n: 0.029999999999999999
  potential_risk_n: 0.10000000000000001
  risk_n: 0.20000000000000001
standardisation:
  mean: [0.079408288077449971]
  scale: [0.12248161171518372]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.82550815222056773
  offset_n: 0
training:
  frames: 566
  level_frames:
    risk_free: 323
    minimal_risk: 113
    potential_risk: 79
    risk: 51
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 292
  mean_log_likelihood: 0.004170528834976055
  peak_true_force_n: 0.42214970227115622
  training_labelling_error: 0.10264900662251655
  training_force_rms_n: 0.0095621788416689196
mixture:
  - weight: 0.23015087813166119
    level: risk_free
    mean: [-0.64482268860616343]
    covariance: [1.4000889615920091e-05]
  - weight: 0.008921734312510551
    level: risk_free
    mean: [-0.31589128118533355]
    covariance: [0.0004295217493857732]
  - weight: 0.094660449049796508
    level: risk_free
    mean: [-0.51668254481399511]
    covariance: [0.0023030135272033765]
  - weight: 0.20693066654984585
    level: risk_free
    mean: [-0.59849581193164558]
    covariance: [0.00048308210786465907]
  - weight: 0.03000765004805872
    level: risk_free
    mean: [-0.38501309110405363]
    covariance: [0.00059532683057053485]
  - weight: 0.106841308218576
    level: minimal_risk
    mean: [-0.22357947851220994]
    covariance: [0.0093903927076968256]
  - weight: 0.092805334890964652
    level: minimal_risk
    mean: [0.05515369970173712]
    covariance: [0.027524904180003296]
  - weight: 0.13957597173144876
    level: potential_risk
    mean: [0.8289800689903043]
    covariance: [0.087123804030628277]
  - weight: 0.090106007067137811
    level: risk
    mean: [2.6479694162381033]
    covariance: [0.55681246319721933]
