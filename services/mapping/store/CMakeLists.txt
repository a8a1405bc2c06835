# cairn_store: the mapping service's journal of records in SQLite (WAL), for recovery after a crash.
find_package(SQLite3 REQUIRED)
cairn_library(store SOURCES src/record_store.cpp DEPS cairn::proto PRIVATE_DEPS SQLite::SQLite3)
