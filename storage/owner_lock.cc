#include "storage/owner_lock.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "storage/sqlite.h"

namespace vorex {
namespace {

// The lock files this process holds, by (device, inode). Every descriptor of a held file stays
// open until its last OwnerLock goes: closing any descriptor of a file drops the process's
// record locks on it.
struct HeldLock {
  pid_t pid = 0;  // the process that took it; a child forked since holds nothing
  std::vector<int> fds{};
  int owners = 0;
};

std::mutex& HeldLocksMutex() {
  static std::mutex mutex;
  return mutex;
}

std::map<std::pair<dev_t, ino_t>, HeldLock>& HeldLocks() {
  static std::map<std::pair<dev_t, ino_t>, HeldLock> locks;
  return locks;
}

std::string Quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

// The held lock of this process for the file at "key", or null.
HeldLock* FindHeld(const std::pair<dev_t, ino_t>& key) {
  auto& locks = HeldLocks();
  const auto it = locks.find(key);
  if (it == locks.end()) return nullptr;
  if (it->second.pid != ::getpid()) {
    // Inherited through fork(): record locks are not, so this process holds nothing. Its copies
    // of the descriptors are its own to close.
    for (int fd : it->second.fds) ::close(fd);
    locks.erase(it);
    return nullptr;
  }
  return &it->second;
}

// The PID of the process holding a lock on "fd"'s file that conflicts with a write lock; none
// when there is none.
std::optional<pid_t> ConflictingHolder(int fd) {
  struct flock query {};
  query.l_type = F_WRLCK;
  query.l_whence = SEEK_SET;
  if (::fcntl(fd, F_GETLK, &query) != 0 || query.l_type == F_UNLCK) return std::nullopt;
  return query.l_pid;
}

// The PID an owner wrote into its lock file, for when the kernel cannot tell (another PID
// namespace reports 0).
std::string PidWrittenIn(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid(text, n > 0 ? static_cast<size_t>(n) : 0);
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid;
}

}  // namespace

std::filesystem::path OwnerLock::LockFileOf(const std::filesystem::path& db) {
  // Through symbolic links: two names of one database share one lock.
  std::error_code ec;
  const std::filesystem::path resolved = std::filesystem::weakly_canonical(db, ec);
  return std::filesystem::path((ec ? db : resolved).string() + ".lock");
}

std::unique_ptr<OwnerLock> OwnerLock::Acquire(const std::filesystem::path& db) {
  const std::filesystem::path lock_file = LockFileOf(db);
  std::lock_guard guard(HeldLocksMutex());
  struct stat status {};
  if (::stat(lock_file.c_str(), &status) == 0) {
    const std::pair key(status.st_dev, status.st_ino);
    if (HeldLock* held = FindHeld(key)) {
      ++held->owners;
      return std::unique_ptr<OwnerLock>(new OwnerLock(lock_file, key.first, key.second));
    }
  }
  const int fd = ::open(lock_file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw StorageError("cannot open the lock file " + Quoted(lock_file) + " of database " +
                       Quoted(db) + ": " + std::strerror(errno));
  }
  if (::fstat(fd, &status) != 0) {
    const int error = errno;
    ::close(fd);
    throw StorageError("cannot stat the lock file " + Quoted(lock_file) + ": " +
                       std::strerror(error));
  }
  const std::pair key(status.st_dev, status.st_ino);
  if (HeldLock* held = FindHeld(key)) {
    // The same file under another name (a link): this process holds it already, and "fd" must
    // stay open as long as the lock does.
    held->fds.push_back(fd);
    ++held->owners;
    return std::unique_ptr<OwnerLock>(new OwnerLock(lock_file, key.first, key.second));
  }
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;  // l_start 0, l_len 0: the whole file, however long
  if (::fcntl(fd, F_SETLK, &lock) != 0) {
    const int error = errno;
    if (error != EACCES && error != EAGAIN) {
      ::close(fd);
      throw StorageError("cannot lock " + Quoted(lock_file) + " (the owner lock of database " +
                         Quoted(db) + "): " + std::strerror(error));
    }
    const std::optional<pid_t> holder = ConflictingHolder(fd);
    std::string pid = holder && *holder > 0 ? std::to_string(*holder) : PidWrittenIn(fd);
    ::close(fd);
    if (pid.empty()) pid = "unknown";
    throw StorageError("database " + Quoted(db) + " is in use by process " + pid +
                       " (it holds the owner lock " + Quoted(lock_file) +
                       "); refusing to open it for writing, nothing was changed. Stop that "
                       "process first; reading (vorex runs list/show) works meanwhile.");
  }
  // For people: who owns it. The lock, not this text, is what counts.
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::close(fd);
    throw StorageError("cannot write the lock file " + Quoted(lock_file) + " of database " +
                       Quoted(db) + ": " + std::strerror(error));
  }
  HeldLocks()[key] = HeldLock{::getpid(), {fd}, 1};
  return std::unique_ptr<OwnerLock>(new OwnerLock(lock_file, key.first, key.second));
}

std::optional<pid_t> OwnerLock::OwnerOf(const std::filesystem::path& db) {
  const std::filesystem::path lock_file = LockFileOf(db);
  std::lock_guard guard(HeldLocksMutex());
  struct stat status {};
  if (::stat(lock_file.c_str(), &status) != 0) return std::nullopt;
  // Opening (and closing) a descriptor of a file this process holds would drop its lock.
  if (FindHeld({status.st_dev, status.st_ino}) != nullptr) return ::getpid();
  const int fd = ::open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  const std::optional<pid_t> holder = ConflictingHolder(fd);
  ::close(fd);
  return holder;
}

OwnerLock::~OwnerLock() {
  std::lock_guard guard(HeldLocksMutex());
  auto& locks = HeldLocks();
  const auto it = locks.find({device_, inode_});
  if (it == locks.end() || it->second.pid != ::getpid()) return;
  if (--it->second.owners > 0) return;
  for (int fd : it->second.fds) ::close(fd);  // drops the lock
  locks.erase(it);
}

}  // namespace vorex
