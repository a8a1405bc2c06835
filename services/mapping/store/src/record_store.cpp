#include "cairn/store/record_store.hpp"

#include <sqlite3.h>

namespace cairn::store {

RecordStore::RecordStore(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}

RecordStore::~RecordStore() {
  if (insert_) sqlite3_finalize(insert_);
  if (db_) sqlite3_close(db_);
}

std::string RecordStore::Message() const { return db_ ? sqlite3_errmsg(db_) : "out of memory"; }

Result<void> RecordStore::Exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string m = err ? err : Message();
    sqlite3_free(err);
    return Error{path_ + ": " + m};
  }
  return Ok();
}

Result<std::unique_ptr<RecordStore>> RecordStore::Open(const std::string& path, const std::string& robot) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr);
  std::unique_ptr<RecordStore> s(new RecordStore(db, path));
  if (rc != SQLITE_OK) return Error{path + ": cannot open the store (" + s->Message() + ")"};
  sqlite3_busy_timeout(db, 2000);
  for (const char* sql : {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=NORMAL",
                          "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
                          "CREATE TABLE IF NOT EXISTS records (seq INTEGER PRIMARY KEY AUTOINCREMENT, channel TEXT NOT NULL, payload BLOB NOT NULL)"}) {
    if (auto ok = s->Exec(sql); !ok) return Error{path + ": not a usable cairn store (" + s->Message() + ")"};
  }
  // Whose store it is.
  sqlite3_stmt* q = nullptr;
  sqlite3_prepare_v2(db, "SELECT value FROM meta WHERE key = 'robot'", -1, &q, nullptr);
  std::string owner;
  if (q && sqlite3_step(q) == SQLITE_ROW) owner = reinterpret_cast<const char*>(sqlite3_column_text(q, 0));
  sqlite3_finalize(q);
  if (owner.empty()) {
    sqlite3_prepare_v2(db, "INSERT INTO meta (key, value) VALUES ('robot', ?1)", -1, &q, nullptr);
    sqlite3_bind_text(q, 1, robot.c_str(), -1, SQLITE_TRANSIENT);
    const int step = sqlite3_step(q);
    sqlite3_finalize(q);
    if (step != SQLITE_DONE) return Error{path + ": cannot write the store (" + s->Message() + ")"};
  } else if (owner != robot) {
    return Error{path + ": the store belongs to robot '" + owner + "', not '" + robot + "'"};
  }
  sqlite3_prepare_v2(db, "SELECT COUNT(*), COALESCE(SUM(LENGTH(payload)), 0) FROM records", -1, &q, nullptr);
  if (q && sqlite3_step(q) == SQLITE_ROW) {
    s->count_ = static_cast<std::size_t>(sqlite3_column_int64(q, 0));
    s->bytes_ = static_cast<std::uint64_t>(sqlite3_column_int64(q, 1));
  }
  sqlite3_finalize(q);
  if (sqlite3_prepare_v2(db, "INSERT INTO records (channel, payload) VALUES (?1, ?2)", -1, &s->insert_, nullptr) != SQLITE_OK) {
    return Error{path + ": " + s->Message()};
  }
  return s;
}

Result<void> RecordStore::Append(const std::vector<StoredRecord>& records) {
  if (records.empty()) return Ok();
  if (auto ok = Exec("BEGIN IMMEDIATE"); !ok) return ok;
  std::uint64_t bytes = 0;
  for (const StoredRecord& r : records) {
    sqlite3_reset(insert_);
    sqlite3_bind_text(insert_, 1, r.channel.c_str(), static_cast<int>(r.channel.size()), SQLITE_TRANSIENT);
    sqlite3_bind_blob(insert_, 2, r.payload.data(), static_cast<int>(r.payload.size()), SQLITE_TRANSIENT);
    if (sqlite3_step(insert_) != SQLITE_DONE) {
      const std::string m = Message();
      (void)Exec("ROLLBACK");
      return Error{path_ + ": append failed (" + m + ")"};
    }
    bytes += r.payload.size();
  }
  if (auto ok = Exec("COMMIT"); !ok) return ok;
  count_ += records.size();
  bytes_ += bytes;
  return Ok();
}

Result<std::size_t> RecordStore::ForEach(const std::function<Result<void>(std::string_view, std::span<const std::uint8_t>)>& f) const {
  sqlite3_stmt* q = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT channel, payload FROM records ORDER BY seq", -1, &q, nullptr) != SQLITE_OK) {
    return Error{path_ + ": " + Message()};
  }
  std::size_t n = 0;
  int rc;
  while ((rc = sqlite3_step(q)) == SQLITE_ROW) {
    const auto* ch = reinterpret_cast<const char*>(sqlite3_column_text(q, 0));
    const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(q, 1));
    const auto size = static_cast<std::size_t>(sqlite3_column_bytes(q, 1));
    if (auto ok = f(ch ? ch : "", std::span<const std::uint8_t>(data, size)); !ok) {
      sqlite3_finalize(q);
      return Error{"record " + std::to_string(n + 1) + ": " + ok.error()};
    }
    ++n;
  }
  sqlite3_finalize(q);
  if (rc != SQLITE_DONE) return Error{path_ + ": reading records failed (" + Message() + ")"};
  return n;
}

}  // namespace cairn::store
