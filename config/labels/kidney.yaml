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
  mean: [0.10104454303589336]
  scale: [0.12972196445211159]
ood_max_mahalanobis2: 22.314033761099783
force_calibration:
  gain: 0.90836343264006236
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
  iterations: 196
  mean_log_likelihood: 0.57192729339729598
  peak_true_force_n: 0.44451399493941529
  training_labelling_error: 0.034768211920529798
  training_force_rms_n: 0.0098473088352552893
mixture:
  - weight: 0.035824611982648295
    level: risk_free
    mean: [-0.76645001553239334]
    covariance: [8.2114095766068964e-05]
  - weight: 0.095952509039382183
    level: risk_free
    mean: [-0.5139983626110155]
    covariance: [0.007586403048319112]
  - weight: 0.32676290713661571
    level: risk_free
    mean: [-0.77881651127613716]
    covariance: [1.1878472181688326e-06]
  - weight: 0.04477123011949953
    level: risk_free
    mean: [-0.6891090211022286]
    covariance: [0.0014797012519940902]
  - weight: 0.1760226142435595
    level: minimal_risk
    mean: [-0.18476510210826133]
    covariance: [0.018505519234548941]
  - weight: 0.057421094365712036
    level: minimal_risk
    mean: [0.25286935250157822]
    covariance: [0.021128550827167147]
  - weight: 0.16390728476821192
    level: potential_risk
    mean: [0.88244863782532268]
    covariance: [0.08914228357666841]
  - weight: 0.099337748344370855
    level: risk
    mean: [2.3705072638568101]
    covariance: [0.18864325921331154]
