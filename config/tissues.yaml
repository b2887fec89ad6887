# Force thresholds of the four levels shown to the surgeon, per tissue (N, magnitude of the tool force).
#   force <  minimal_risk_n                     risk-free       green
#   minimal_risk_n   <= force < potential_risk_n  minimal risk    yellow
#   potential_risk_n <= force < risk_n            potential risk  orange
#   force >= risk_n                              risk            red
# The true level of a training or evaluation frame comes from its true tool force and these values;
# a label model records the thresholds it was trained with. Rationale: docs/decisions/0500.
tissues:
  brain:
    minimal_risk_n: 0.03
    potential_risk_n: 0.10
    risk_n: 0.20
    source: >-
      Literature anchors. Marcus et al. 2014, Forces exerted during microneurosurgery: a cadaver
      study (Int J Med Robot, doi 10.1002/rcs.1568): mean force 0.03 N for sharp and 0.22 N for blunt
      arachnoid dissection. Aggravi et al. 2016 (Med Biol Eng Comput 54:1229): tool-tissue forces of
      0.01-0.59 N on a brain phantom. Golahmadi et al. 2021 systematic review (Ann Med Surg, PMC8058906):
      nervous tissue needs the least force (mean of average forces 0.4 N). Engineering choice of the
      mapping: below the gentlest routine manoeuvre (0.03 N) is risk-free, risk starts just below the
      mean force of blunt dissection (0.20 N), potential risk at half of that.
  kidney:
    minimal_risk_n: 0.04
    potential_risk_n: 0.14
    risk_n: 0.28
    source: >-
      Engineering choice. No published damage threshold for indenting renal parenchyma with a blunt
      tool was found; published laparoscopic damage forces (Heijnsdijk et al. 2004, Surg Endosc
      18:974: 15-37 N pinch force on bowel; Barrie et al. 2018, Surg Endosc, doi
      10.1007/s00464-018-6172-6: colon histology changes from 20 N held 30 s) concern grasping of
      tougher hollow organs and do not transfer. The brain thresholds are scaled by the ratio of the
      seed's Young moduli (kidney 1500 Pa / brain 1085 Pa = 1.38, config/materials.yaml) so the same
      tool at the same indentation gives the same level (a strain-equivalence argument), rounded to 0.01 N.
  sponge:
    minimal_risk_n: 1.0
    potential_risk_n: 4.0
    risk_n: 9.0
    source: >-
      Engineering choice for the test material (a sponge is not damaged). The forces the simulated
      sponge (config/materials.yaml) exerts on the seed's 8 mm flat tool at the depths where the kidney
      under its 15 mm tool crosses its thresholds (1.6, 4.6 and 8.1 mm; drivers/sim/README.md), rounded,
      so a sponge press exercises all four levels at the same indentation depths as the tissues.
