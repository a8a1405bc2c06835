// An append-only journal of a robot's records (its keyframes, loops, deltas and what its peers
// sent) in SQLite, WAL mode: each append is a committed transaction, so a process killed with
// SIGKILL loses nothing it appended (the WAL is in the file system before Append returns; only a
// power cut may lose the last ones with synchronous=NORMAL). Records are opaque bytes with a
// channel name; the service decides their encoding. A store belongs to one robot and refuses to
// open for another.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cairn/result.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace cairn::store {

struct StoredRecord {
  std::string channel;
  std::vector<std::uint8_t> payload;
};

class RecordStore {
 public:
  /// Opens (creating if needed) the store at `path` for `robot`; an error names the problem (not
  /// a database, another robot's store, unwritable).
  static Result<std::unique_ptr<RecordStore>> Open(const std::string& path, const std::string& robot);
  ~RecordStore();
  RecordStore(const RecordStore&) = delete;
  RecordStore& operator=(const RecordStore&) = delete;

  /// Appends records in one transaction, in order.
  Result<void> Append(const std::vector<StoredRecord>& records);
  /// Calls f for every record in append order; stops at and returns f's first error.
  Result<std::size_t> ForEach(const std::function<Result<void>(std::string_view channel, std::span<const std::uint8_t> payload)>& f) const;
  std::size_t count() const { return count_; }
  std::uint64_t bytes() const { return bytes_; }
  const std::string& path() const { return path_; }

 private:
  RecordStore(sqlite3* db, std::string path);
  Result<void> Exec(const char* sql);
  std::string Message() const;

  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  std::string path_;
  std::size_t count_ = 0;
  std::uint64_t bytes_ = 0;
};

}  // namespace cairn::store
