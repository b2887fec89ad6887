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
  mean: [2.7662237266124254]
  scale: [3.8102244175647395]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.93518144025682692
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
  iterations: 40
  mean_log_likelihood: 0.72272136186485536
  peak_true_force_n: 13.158858809697884
  training_labelling_error: 0.046357615894039736
  training_force_rms_n: 0.46618769332513882
mixture:
  - weight: 0.36007710021522438
    level: risk_free
    mean: [-0.72582996639538211]
    covariance: [1.2909918802881659e-06]
  - weight: 0.030307754957577999
    level: risk_free
    mean: [-0.45521145011141972]
    covariance: [0.001277840910289665]
  - weight: 0.054056224459264932
    level: risk_free
    mean: [-0.66875521997311471]
    covariance: [0.0010989379382297234]
  - weight: 0.037346999838131327
    level: risk_free
    mean: [-0.5684878838256946]
    covariance: [0.00075411090636992302]
  - weight: 0.16049186125936429
    level: minimal_risk
    mean: [-0.25555540474657834]
    covariance: [0.020736443263777913]
  - weight: 0.096130655296927062
    level: minimal_risk
    mean: [0.055343904752080286]
    covariance: [0.026156105287455239]
  - weight: 0.17880794701986755
    level: potential_risk
    mean: [0.84008050793733935]
    covariance: [0.13894197783884152]
  - weight: 0.082781456953642391
    level: risk
    mean: [2.6336107096517822]
    covariance: [0.3120457901133103]
