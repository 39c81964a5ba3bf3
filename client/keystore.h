#pragma once
// The fleet's keys and certificates, laid out as an SROS2 keystore so that the same files
// serve vorex's TLS (client/tls.h), DDS Security and a ROS 2 robot (ROS_SECURITY_KEYSTORE,
// ROS_SECURITY_ENCLAVE_OVERRIDE=/<name>):
//
//   DIR/public/ca.cert.pem              the CA (self-signed, EC P-256); identity_ca.cert.pem
//                                       and permissions_ca.cert.pem are copies of it
//   DIR/private/ca.key.pem              its key (mode 0600); identity_ca.key.pem and
//                                       permissions_ca.key.pem likewise
//   DIR/enclaves/governance.xml, .p7s   DDS governance: every topic of the domain encrypted,
//                                       authenticated, read and write access controlled
//   DIR/enclaves/<name>/cert.pem        the enclave's certificate: subject CN=<name>, O=vorex,
//                                       OU=<role> (robot, operator, server)
//   DIR/enclaves/<name>/key.pem         its key (mode 0600)
//   DIR/enclaves/<name>/permissions.xml, .p7s   the topics it may use (its own, for a robot)
//   DIR/enclaves/<name>/{governance.p7s, identity_ca.cert.pem, permissions_ca.cert.pem}
//
// Signed files are S/MIME (PKCS#7, detached, text), as `openssl smime -sign -text` writes
// them and as DDS Security plugins read them. Failures throw KeystoreError naming the file.

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace vorex {

class KeystoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class EnclaveRole { kRobot, kOperator, kServer };
std::string_view ToString(EnclaveRole role);

struct Validity {
  std::chrono::system_clock::time_point not_before = std::chrono::system_clock::now();
  std::chrono::hours duration{24 * 365};
};

// Creates the keystore's CA and governance in "dir" (created when missing). Refuses a
// directory that already holds a CA unless "overwrite".
void InitKeystore(const std::filesystem::path& dir, const Validity& validity,
                  bool overwrite = false);

struct EnclaveOptions {
  EnclaveRole role = EnclaveRole::kRobot;
  Validity validity;
  // kServer: the names and addresses clients reach it by (subjectAltName DNS / IP);
  // "localhost", 127.0.0.1 and ::1 are always there.
  std::vector<std::string> hosts;
  uint32_t dds_domain_min = 0,
           dds_domain_max = 230;  // the domains the permissions grant (Cyclone parses at most 230)
};

// Makes (or remakes) enclave "name" of the keystore in "dir": key, certificate signed by the
// CA, permissions signed by the CA, copies of the public files. "name" is a robot name: 1 to
// 64 of [A-Za-z0-9_].
void AddEnclave(const std::filesystem::path& dir, const std::string& name,
                const EnclaveOptions& options);

// The DDS topics an enclave may publish and subscribe (its permissions).
struct TopicPermissions {
  std::vector<std::string> publish, subscribe;
};
TopicPermissions PermittedTopics(const std::string& name, EnclaveRole role);

// The enclave's directory: dir/enclaves/<name>.
std::filesystem::path EnclaveDir(const std::filesystem::path& dir, const std::string& name);

}  // namespace vorex
