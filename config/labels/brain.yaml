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
  mean: [0.093423774529413181]
  scale: [0.1332601114843916]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.83296215337420232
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
  iterations: 233
  mean_log_likelihood: -0.098947227385927067
  peak_true_force_n: 0.42214970227115622
  training_labelling_error: 0.018211920529801324
  training_force_rms_n: 0.0070172544077145892
mixture:
  - weight: 0.21313402140894169
    level: risk_free
    mean: [-0.69606715528240648]
    covariance: [1.2548749317438343e-05]
  - weight: 0.074208695998496707
    level: risk_free
    mean: [-0.48816224737984276]
    covariance: [0.0026943028615483942]
  - weight: 0.058243229303225487
    level: risk_free
    mean: [-0.60261368835908014]
    covariance: [0.0009628072594641601]
  - weight: 0.18918226520986595
    level: risk_free
    mean: [-0.65340150521191143]
    covariance: [0.00042596960764511706]
  - weight: 0.061490729933427767
    level: minimal_risk
    mean: [-0.32104142473835429]
    covariance: [0.0027597926264030944]
  - weight: 0.13056225019902257
    level: minimal_risk
    mean: [-0.0936088977600881]
    covariance: [0.020135378099401913]
  - weight: 0.1490066225165563
    level: potential_risk
    mean: [0.62391707501717331]
    covariance: [0.052067492708095742]
  - weight: 0.12417218543046357
    level: risk
    mean: [2.2733489201996866]
    covariance: [0.47526039123567448]
