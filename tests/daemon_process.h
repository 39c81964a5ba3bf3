#pragma once
// Test support: a real vorexd (or any) child process. Starts it with arguments, reads the
// "listening tcp://HOST:PORT" line from its stdout, stops it with a signal and reports how it
// exited. Its stderr goes to a file in the test's directory so a failure can show the log.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/dds_domain.h"

namespace vorex::testing {

// A fresh directory under the system temp dir, removed when this goes out of scope.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("vorex-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

class ChildProcess {
 public:
  // "max_open_files": the child's RLIMIT_NOFILE, when given.
  ChildProcess(const std::string& binary, const std::vector<std::string>& args,
               const std::filesystem::path& log_file,
               std::optional<rlim_t> max_open_files = std::nullopt)
      : log_file_(log_file) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      const int err = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (err >= 0) ::dup2(err, STDERR_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      if (max_open_files) {
        const rlimit limit{*max_open_files, *max_open_files};
        if (::setrlimit(RLIMIT_NOFILE, &limit) != 0) ::_exit(126);
      }
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(binary.c_str()));
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(binary.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_ = out[0];
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      Wait();
    }
    if (out_ >= 0) ::close(out_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The next line of the child's stdout, or nullopt at its end or after "timeout".
  std::optional<std::string> ReadLine(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd fd{out_, POLLIN, 0};
      if (::poll(&fd, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(out_, chunk, sizeof chunk);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }

  void Signal(int signal) { ::kill(pid_, signal); }
  // Waits for the child to exit; its exit code, or 128 + the signal that killed it.
  int Wait() {
    if (exited_) return status_;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    exited_ = true;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return status_;
  }
  // Whether the child is still running (without waiting for it).
  bool Running() {
    if (exited_) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == 0) return true;
    exited_ = true;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  std::string Log() const {
    std::ifstream in(log_file_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  pid_t pid() const { return pid_; }

 private:
  std::filesystem::path log_file_;
  pid_t pid_ = -1;
  int out_ = -1;
  std::string buffer_;
  bool exited_ = false;
  int status_ = 0;
};

// A vorexd on loopback, port 0 (unless "extra" has a --listen), its database and log in "dir".
// Extra flags after the defaults;
// "max_open_files" limits its file descriptors (RLIMIT_NOFILE).
class Daemon {
 public:
  Daemon(const std::filesystem::path& dir, std::vector<std::string> extra = {},
         const std::string& db_name = "vorex.db",
         std::optional<rlim_t> max_open_files = std::nullopt)
      : db_(dir / db_name) {
    std::vector<std::string> args = {"--db", db_.string()};
    bool dds = false, listen = false;
    for (const std::string& a : extra) {
      dds = dds || a == "--dds-domain";
      listen = listen || a == "--listen";
    }
    if (!listen) args.insert(args.begin(), {"--listen", "127.0.0.1:0"});
    if (!dds) args.push_back("--no-dds");
    args.insert(args.end(), extra.begin(), extra.end());
    process_.emplace(VOREXD, args, dir / ("vorexd-" + std::to_string(++count_) + ".log"),
                     max_open_files);
    const std::optional<std::string> line = process_->ReadLine(std::chrono::seconds(60));
    // "tls://" from a daemon started with --tls-cert, --tls-key, --tls-ca.
    const std::string prefix = "listening tcp://127.0.0.1:";
    const std::string tls_prefix = "listening tls://127.0.0.1:";
    if (!line || (line->rfind(prefix, 0) != 0 && line->rfind(tls_prefix, 0) != 0)) {
      throw std::runtime_error("vorexd did not start: " + line.value_or("(no output)") + "\n" +
                               process_->Log());
    }
    port_ = std::stoi(line->substr(prefix.size()));
  }
  uint16_t port() const { return static_cast<uint16_t>(port_); }
  std::string url() const { return "tcp://127.0.0.1:" + std::to_string(port_); }
  const std::filesystem::path& db() const { return db_; }
  ChildProcess& process() { return *process_; }
  // SIGTERM and wait: the exit code.
  int Stop() {
    process_->Signal(SIGTERM);
    return process_->Wait();
  }

 private:
  static inline int count_ = 0;
  std::filesystem::path db_;
  std::optional<ChildProcess> process_;
  int port_ = 0;
};

// Runs a shell command; its stdout and exit code.
inline std::pair<std::string, int> RunCommand(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("popen failed");
  std::string out;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  const int status = ::pclose(pipe);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status)};
}

}  // namespace vorex::testing
