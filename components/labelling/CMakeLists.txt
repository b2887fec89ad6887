# Force estimate and four-level force labelling with a Gaussian mixture fitted by EM.
tt_add_library(labelling
  SOURCES src/features.cpp src/levels.cpp src/gmm.cpp src/label_model.cpp src/labeller.cpp src/trainer.cpp src/frames_csv.cpp
  PUBLIC_LIBS Eigen3::Eigen tissuetrack::config)

tt_add_test(labelling_test
  SOURCES tests/features_test.cpp tests/gmm_test.cpp tests/labeller_test.cpp tests/label_model_test.cpp
          tests/trainer_test.cpp tests/frames_csv_test.cpp
  LIBS tissuetrack::labelling
  LABELS unit)
