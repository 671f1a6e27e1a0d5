flexvi_area(service
  SOURCES registry.cc
  DEPS flexvi_core SQLite::SQLite3 nlohmann_json::nlohmann_json
  TESTS registry_test.cc)
