# Strict YAML configuration files, and config/tasks.yaml into the real-time core's task table.
tt_add_library(config
  SOURCES src/yaml_reader.cpp src/task_table_file.cpp
  PUBLIC_LIBS yaml-cpp tissuetrack::rt)
target_compile_definitions(tt_config PRIVATE TT_SOURCE_CONFIG_DIR="${TT_CONFIG_DIR}" TT_INSTALLED_CONFIG_DIR="${TT_INSTALL_CONFIG_DIR}")

tt_add_test(config_test SOURCES tests/yaml_reader_test.cpp tests/task_table_file_test.cpp LIBS tissuetrack::config LABELS unit)
