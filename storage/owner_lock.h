#pragma once
// The exclusive owner lock of a vorex database: one process at a time may write the file. It is
// a POSIX record lock (fcntl F_SETLK, write lock over the whole file) on "<db>.lock" beside the
// database, which also holds the owner's PID as text for people (`cat vorex.db.lock`). The lock
// dies with the process, however it ends (kill -9 included): there is no stale lock to clean up,
// and the ".lock" file left behind is harmless.
//
// Within one process, every OwnerLock on the same file shares one lock (POSIX record locks
// belong to the process, and closing any descriptor of the file would drop them): several
// RunStores of one process may write the same database, as before; another process may not.
// Readers take no lock.

#include <sys/types.h>

#include <filesystem>
#include <memory>
#include <optional>

namespace vorex {

class OwnerLock {
 public:
  // Takes the owner lock of database "db" at once (never waits). Throws StorageError naming
  // "db" and the PID of the process that owns it when another process does, or naming the lock
  // file when it cannot be created or locked.
  static std::unique_ptr<OwnerLock> Acquire(const std::filesystem::path& db);

  // The lock file of database "db": "<db>.lock", beside the file a symbolic link "db" points
  // to.
  static std::filesystem::path LockFileOf(const std::filesystem::path& db);
  // The PID of the process that owns database "db", none when no process does (a lock held
  // by this process counts: its own PID).
  static std::optional<pid_t> OwnerOf(const std::filesystem::path& db);

  OwnerLock(const OwnerLock&) = delete;
  OwnerLock& operator=(const OwnerLock&) = delete;
  // Drops the lock when the last OwnerLock of the file in this process goes.
  ~OwnerLock();

  const std::filesystem::path& lock_file() const { return lock_file_; }

 private:
  OwnerLock(std::filesystem::path lock_file, dev_t device, ino_t inode)
      : lock_file_(std::move(lock_file)), device_(device), inode_(inode) {}

  std::filesystem::path lock_file_;
  dev_t device_;  // with inode_: the lock file's entry in this process's table of held locks
  ino_t inode_;
};

}  // namespace vorex
