# tissuetrack force-label model (written by `tissuetrack labels train`; do not edit by hand)
format: tissuetrack-label-model
version: 1
tissue: kidney
features: [force_n]
components: 8
thresholds:
  minimal_risk_n: 0.040000000000000001
  potential_risk_n: 0.14000000000000001
  risk_n: 0.28000000000000003
standardisation:
  mean: [0.10217656465328175]
  scale: [0.13159068649560909]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.89749990395127499
  offset_n: 0
fem_model:
  id: kidney
  elements: 6016
  nodes: 1367
  law: neo_hookean
  youngs_modulus_pa: 1500
  poisson_ratio: 0.45000000000000001
  density_kg_m3: 1000
training:
  frames: 604
  level_frames:
    risk_free: 304
    minimal_risk: 141
    potential_risk: 99
    risk: 60
  recordings: 3
  fit: per_level
  seed: 1
  iterations: 324
  mean_log_likelihood: 0.55164133492564171
  peak_true_force_n: 0.44451399493941529
  training_labelling_error: 0.033112582781456956
  training_force_rms_n: 0.0069818039434900361
mixture:
  - weight: 0.32927464925718519
    level: risk_free
    mean: [-0.77624215552636167]
    covariance: [1.4024266756304269e-06]
  - weight: 0.054627204249748193
    level: risk_free
    mean: [-0.69807929106575672]
    covariance: [0.001586526139858788]
  - weight: 0.021200072244944471
    level: risk_free
    mean: [-0.76955531887556816]
    covariance: [1.4780854698006928e-05]
  - weight: 0.098209332526267915
    level: risk_free
    mean: [-0.5221841626832614]
    covariance: [0.0070902983901694923]
  - weight: 0.16266232371432909
    level: minimal_risk
    mean: [-0.2089170233854406]
    covariance: [0.01305009704623975]
  - weight: 0.070781384894942428
    level: minimal_risk
    mean: [0.20929278394496659]
    covariance: [0.021705468116114811]
  - weight: 0.16390728476821192
    level: potential_risk
    mean: [0.87693273120186943]
    covariance: [0.082766329798044908]
  - weight: 0.099337748344370855
    level: risk
    mean: [2.3834061712318548]
    covariance: [0.17198866594318252]
