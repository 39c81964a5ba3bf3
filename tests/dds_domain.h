#pragma once
// Test support: a DDS domain id per test process, so that tests run in parallel (ctest -j)
// never share a domain.

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace vorex::testing {

// A DDS domain id (20 to 229) that no other test process on this machine holds: each
// candidate is leased with an flock on /tmp/vorex-dds-domain-N.lock, held until this process
// exits (the kernel drops it even after a kill -9). Each call leases another domain.
inline uint32_t LeaseDdsDomain() {
  constexpr uint32_t kFirst = 20, kCount = 210;
  static uint32_t next = static_cast<uint32_t>(::getpid());
  for (uint32_t tries = 0; tries < kCount; ++tries) {
    const uint32_t domain = kFirst + (next++ % kCount);
    const std::string path = "/tmp/vorex-dds-domain-" + std::to_string(domain) + ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return domain;  // fd stays open: the lease
    ::close(fd);
  }
  throw std::runtime_error("no free DDS domain id for the test");
}

}  // namespace vorex::testing
