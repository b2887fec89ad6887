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
  mean: [0.10200022251557103]
  scale: [0.13077068116204174]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.90089537530145924
  offset_n: 0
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
  iterations: 165
  mean_log_likelihood: 0.53373133919665094
  peak_true_force_n: 0.44451399493941529
  training_labelling_error: 0.033112582781456956
  training_force_rms_n: 0.0091151482863198394
mixture:
  - weight: 0.051960224721643876
    level: risk_free
    mean: [-0.70268271205136645]
    covariance: [0.001602784460169105]
  - weight: 0.32082921628171046
    level: risk_free
    mean: [-0.77981453420030122]
    covariance: [1.2647153615424957e-06]
  - weight: 0.096986637434637396
    level: risk_free
    mean: [-0.50951018007767668]
    covariance: [0.0076557669438713088]
  - weight: 0.033535179840153972
    level: risk_free
    mean: [-0.77187898524238008]
    covariance: [1.9696635930755127e-05]
  - weight: 0.1690303512439601
    level: minimal_risk
    mean: [-0.19613603626044865]
    covariance: [0.016655890951029022]
  - weight: 0.064413357365311452
    level: minimal_risk
    mean: [0.24217843522045968]
    covariance: [0.022199810828405109]
  - weight: 0.16390728476821192
    level: potential_risk
    mean: [0.87766181081767469]
    covariance: [0.086198289906061348]
  - weight: 0.099337748344370855
    level: risk
    mean: [2.3726918895108584]
    covariance: [0.19239075138244183]
