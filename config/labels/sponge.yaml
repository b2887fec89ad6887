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
  mean: [2.746056769648634]
  scale: [3.8212511065465553]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.93737682471344252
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
  iterations: 150
  mean_log_likelihood: 0.73319466952266477
  peak_true_force_n: 13.158858809697884
  training_labelling_error: 0.031456953642384107
  training_force_rms_n: 0.3872073530947383
mixture:
  - weight: 0.036955684907101896
    level: risk_free
    mean: [-0.69048965717356925]
    covariance: [0.00036636047037723313]
  - weight: 0.077345144957387049
    level: risk_free
    mean: [-0.57835423147447063]
    covariance: [0.0030465312650800741]
  - weight: 0.35025676094869729
    level: risk_free
    mean: [-0.71852541707057027]
    covariance: [1.1422197847400627e-06]
  - weight: 0.017230488657012513
    level: risk_free
    mean: [-0.46920927565601206]
    covariance: [0.00042753762594046046]
  - weight: 0.052086301716018413
    level: minimal_risk
    mean: [-0.37772844224857061]
    covariance: [0.0050263528361485267]
  - weight: 0.20453621484027296
    level: minimal_risk
    mean: [-0.082427063830599737]
    covariance: [0.029737583198015831]
  - weight: 0.17880794701986755
    level: potential_risk
    mean: [0.80335829983533658]
    covariance: [0.13222982574410241]
  - weight: 0.082781456953642391
    level: risk
    mean: [2.6925166281201869]
    covariance: [0.2087920063947096]
