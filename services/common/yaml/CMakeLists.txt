# cairn_yaml: strict reading of YAML files (mission files, world files): unknown keys and wrong
# types are errors naming the field.
cairn_library(yaml SOURCES src/strict.cpp DEPS yaml-cpp)
