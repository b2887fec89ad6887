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
  mean: [2.7643671687787452]
  scale: [3.8078278293684549]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.93680094880819076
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
  iterations: 225
  mean_log_likelihood: 0.81584864909998045
  peak_true_force_n: 13.158858809697884
  training_labelling_error: 0.043046357615894038
  training_force_rms_n: 0.41851231555122531
mixture:
  - weight: 0.36227839634339493
    level: risk_free
    mean: [-0.72593471577015867]
    covariance: [1.0370339875602932e-06]
  - weight: 0.02663397624865119
    level: risk_free
    mean: [-0.44707781196534663]
    covariance: [0.0008784631829149357]
  - weight: 0.042328048120176542
    level: risk_free
    mean: [-0.56658841408452187]
    covariance: [0.00099208043125318854]
  - weight: 0.050547658757976031
    level: risk_free
    mean: [-0.66770642624762366]
    covariance: [0.00098339815609066808]
  - weight: 0.12706293706168192
    level: minimal_risk
    mean: [-0.27937236762980594]
    covariance: [0.018852650861274495]
  - weight: 0.12955957949460944
    level: minimal_risk
    mean: [0.00086728903697006615]
    covariance: [0.034115670474563362]
  - weight: 0.17880794701986755
    level: potential_risk
    mean: [0.8301730375109998]
    covariance: [0.12495173605406713]
  - weight: 0.082781456953642391
    level: risk
    mean: [2.652471728311498]
    covariance: [0.27541284726319648]
