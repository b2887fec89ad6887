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
  mean: [0.10214037038353357]
  scale: [0.13092499851721026]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.89974814557195371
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
  iterations: 246
  mean_log_likelihood: 0.53098646538734606
  peak_true_force_n: 0.44451399493941529
  training_labelling_error: 0.038079470198675497
  training_force_rms_n: 0.0091679089462843762
mixture:
  - weight: 0.033772419518085475
    level: risk_free
    mean: [-0.77262124306693136]
    covariance: [2.3033913518808272e-05]
  - weight: 0.32006270778380153
    level: risk_free
    mean: [-0.779960956353]
    covariance: [1.2741397863872032e-06]
  - weight: 0.098805402685365848
    level: risk_free
    mean: [-0.51356042912218258]
    covariance: [0.0079753793337686684]
  - weight: 0.05067072829089278
    level: risk_free
    mean: [-0.70516383133113392]
    covariance: [0.0015474769786718108]
  - weight: 0.16671474554621088
    level: minimal_risk
    mean: [-0.19892405735257176]
    covariance: [0.016218105562825397]
  - weight: 0.066728963063060656
    level: minimal_risk
    mean: [0.23759480086724832]
    covariance: [0.023792255550484875]
  - weight: 0.16390728476821192
    level: potential_risk
    mean: [0.87735426201213973]
    covariance: [0.085664383151155876]
  - weight: 0.099337748344370855
    level: risk
    mean: [2.372791635423591]
    covariance: [0.18986984129309081]
