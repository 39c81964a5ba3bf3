#include "client/keystore.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <boost/asio/ip/address.hpp>
#include <cctype>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>

namespace vorex {
namespace {

namespace fs = std::filesystem;

template <class T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using CertPtr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

// OpenSSL's last error, for a message.
std::string OpenSslError() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "unknown OpenSSL error";
  char text[256];
  ERR_error_string_n(e, text, sizeof text);
  return text;
}

void Check(bool ok, const std::string& what) {
  if (!ok) throw KeystoreError(what + ": " + OpenSslError());
}

KeyPtr NewKey() {
  KeyPtr key(EVP_EC_gen("P-256"));
  Check(key != nullptr, "generating an EC P-256 key");
  return key;
}

std::string ReadFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw KeystoreError(file.string() + ": cannot read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFile(const fs::path& file, const std::string& text, bool secret = false) {
  fs::create_directories(file.parent_path());
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (!out) throw KeystoreError(file.string() + ": cannot write");
    if (secret) ::chmod(file.c_str(), 0600);
    out << text;
    if (!out) throw KeystoreError(file.string() + ": cannot write");
  }
  if (secret) ::chmod(file.c_str(), 0600);
}

std::string Pem(const X509* cert) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  Check(PEM_write_bio_X509(bio.get(), cert) == 1, "writing a certificate");
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<size_t>(n));
}

std::string Pem(EVP_PKEY* key) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  Check(PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr) == 1,
        "writing a key");
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<size_t>(n));
}

CertPtr LoadCert(const fs::path& file) {
  const std::string text = ReadFile(file);
  BioPtr bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  CertPtr cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) throw KeystoreError(file.string() + ": not a PEM certificate: " + OpenSslError());
  return cert;
}

KeyPtr LoadKey(const fs::path& file) {
  const std::string text = ReadFile(file);
  BioPtr bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  KeyPtr key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  if (!key) throw KeystoreError(file.string() + ": not a PEM private key: " + OpenSslError());
  return key;
}

void AddExtension(X509* cert, X509* issuer, int nid, const std::string& value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value.c_str());
  Check(ext != nullptr, "certificate extension " + value);
  X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
}

// A certificate for "key" with "subject", signed by "issuer_key" (issuer: nullptr for a
// self-signed one). "extensions": (nid, value) in OpenSSL's configuration syntax.
CertPtr MakeCert(EVP_PKEY* key, const std::vector<std::pair<std::string, std::string>>& subject,
                 X509* issuer, EVP_PKEY* issuer_key, const Validity& validity,
                 const std::vector<std::pair<int, std::string>>& extensions) {
  CertPtr cert(X509_new());
  Check(cert != nullptr, "X509_new");
  X509_set_version(cert.get(), 2);
  unsigned char serial[16];
  Check(RAND_bytes(serial, sizeof serial) == 1, "random serial");
  serial[0] &= 0x7f;  // positive
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get()));
  BN_free(bn);
  const time_t from = std::chrono::system_clock::to_time_t(validity.not_before);
  const time_t to = std::chrono::system_clock::to_time_t(validity.not_before + validity.duration);
  Check(ASN1_TIME_set(X509_getm_notBefore(cert.get()), from) != nullptr, "notBefore");
  Check(ASN1_TIME_set(X509_getm_notAfter(cert.get()), to) != nullptr, "notAfter");
  X509_NAME* name = X509_get_subject_name(cert.get());
  for (const auto& [field, value] : subject) {
    Check(X509_NAME_add_entry_by_txt(name, field.c_str(), MBSTRING_UTF8,
                                     reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1,
                                     0) == 1,
          "subject " + field);
  }
  X509_set_issuer_name(cert.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509_set_pubkey(cert.get(), key);
  for (const auto& [nid, value] : extensions) {
    AddExtension(cert.get(), issuer ? issuer : cert.get(), nid, value);
  }
  Check(X509_sign(cert.get(), issuer_key, EVP_sha256()) > 0, "signing a certificate");
  return cert;
}

// "text" signed by the CA as S/MIME (detached, text): what DDS Security reads.
std::string SignSmime(const std::string& text, X509* ca, EVP_PKEY* ca_key) {
  BioPtr in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  const int flags = PKCS7_DETACHED | PKCS7_TEXT;
  Pkcs7Ptr p7(PKCS7_sign(ca, ca_key, nullptr, in.get(), flags));
  Check(p7 != nullptr, "signing");
  BioPtr data(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  BioPtr out(BIO_new(BIO_s_mem()));
  Check(SMIME_write_PKCS7(out.get(), p7.get(), data.get(), flags) == 1, "writing S/MIME");
  char* bytes = nullptr;
  const long n = BIO_get_mem_data(out.get(), &bytes);
  return std::string(bytes, static_cast<size_t>(n));
}

std::string XmlTime(std::chrono::system_clock::time_point t) {
  const time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  ::gmtime_r(&tt, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  return text;
}

std::string Governance() {
  // One rule for every domain and topic: nobody unauthenticated joins, discovery and liveliness
  // are encrypted, every sample is encrypted and signed, every reader and writer needs a grant.
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>230</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string TopicList(const std::vector<std::string>& topics) {
  std::string out;
  for (const std::string& t : topics) out += "            <topic>" + t + "</topic>\n";
  return out;
}

std::string Permissions(const std::string& name, const std::string& subject,
                        const EnclaveOptions& options) {
  const TopicPermissions topics = PermittedTopics(name, options.role);
  const std::string domains = "<id_range><min>" + std::to_string(options.dds_domain_min) +
                              "</min><max>" + std::to_string(options.dds_domain_max) +
                              "</max></id_range>";
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" +
         name + R"(">
      <subject_name>)" +
         subject + R"(</subject_name>
      <validity>
        <not_before>)" +
         XmlTime(options.validity.not_before) + R"(</not_before>
        <not_after>)" +
         XmlTime(options.validity.not_before + options.validity.duration) + R"(</not_after>
      </validity>
      <allow_rule>
        <domains>)" +
         domains + R"(</domains>
        <publish>
          <topics>
)" + TopicList(topics.publish) +
         R"(          </topics>
        </publish>
        <subscribe>
          <topics>
)" + TopicList(topics.subscribe) +
         R"(          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

// The subject as DDS Security permissions name it (RFC 4514 order, as OpenSSL prints it).
std::string SubjectString(X509* cert) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(bio.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<size_t>(n));
}

bool ValidName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

}  // namespace

std::string_view ToString(EnclaveRole role) {
  switch (role) {
    case EnclaveRole::kRobot:
      return "robot";
    case EnclaveRole::kOperator:
      return "operator";
    case EnclaveRole::kServer:
      return "server";
  }
  return "robot";
}

fs::path EnclaveDir(const fs::path& dir, const std::string& name) {
  return dir / "enclaves" / name;
}

TopicPermissions PermittedTopics(const std::string& name, EnclaveRole role) {
  TopicPermissions p;
  switch (role) {
    case EnclaveRole::kServer:
      p.publish = {"*"};
      p.subscribe = {"*"};
      break;
    case EnclaveRole::kRobot:
      // rt/vorex/odom_*, rt/vorex/alignment: an odom robot's (protocol version 2).
      p.publish = {"rt/" + name + "/scan",    "rt/" + name + "/pose",  "rt/vorex/hello",
                   "rt/vorex/odom_hello",     "rt/vorex/goal_request", "rt/vorex/goal_outcome",
                   "rt/vorex/episode_report", "rt/vorex/bye",          "ros_discovery_info"};
      p.subscribe = {"rt/" + name + "/goal_pose",
                     "rt/map",
                     "rt/vorex/welcome",
                     "rt/vorex/goal",
                     "rt/vorex/odom_goal",
                     "rt/vorex/alignment",
                     "rt/vorex/error",
                     "rt/vorex/server_bye",
                     "rt/vorex/events",
                     "ros_discovery_info"};
      break;
    case EnclaveRole::kOperator:
      p.publish = {"rt/vorex/command", "ros_discovery_info"};
      p.subscribe = {"rt/vorex/command_answer", "rt/vorex/events", "rt/map", "ros_discovery_info"};
      break;
  }
  return p;
}

void InitKeystore(const fs::path& dir, const Validity& validity, bool overwrite) {
  if (!overwrite && fs::exists(dir / "private" / "ca.key.pem")) {
    throw KeystoreError((dir / "private" / "ca.key.pem").string() +
                        ": the keystore has a CA already (--force makes a new one, and every "
                        "certificate it signed stops being trusted)");
  }
  const KeyPtr key = NewKey();
  const CertPtr ca =
      MakeCert(key.get(), {{"O", "vorex"}, {"CN", "vorex fleet CA"}}, nullptr, key.get(), validity,
               {{NID_basic_constraints, "critical,CA:TRUE"},
                {NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature"},
                {NID_subject_key_identifier, "hash"}});
  const std::string cert_pem = Pem(ca.get());
  const std::string key_pem = Pem(key.get());
  WriteFile(dir / "public" / "ca.cert.pem", cert_pem);
  WriteFile(dir / "public" / "identity_ca.cert.pem", cert_pem);
  WriteFile(dir / "public" / "permissions_ca.cert.pem", cert_pem);
  WriteFile(dir / "private" / "ca.key.pem", key_pem, true);
  WriteFile(dir / "private" / "identity_ca.key.pem", key_pem, true);
  WriteFile(dir / "private" / "permissions_ca.key.pem", key_pem, true);
  ::chmod((dir / "private").c_str(), 0700);
  const std::string governance = Governance();
  WriteFile(dir / "enclaves" / "governance.xml", governance);
  WriteFile(dir / "enclaves" / "governance.p7s", SignSmime(governance, ca.get(), key.get()));
}

void AddEnclave(const fs::path& dir, const std::string& name, const EnclaveOptions& options) {
  if (!ValidName(name)) {
    throw KeystoreError("\"" + name + "\": an enclave name is 1 to 64 of A-Z a-z 0-9 _");
  }
  const CertPtr ca = LoadCert(dir / "public" / "identity_ca.cert.pem");
  const KeyPtr ca_key = LoadKey(dir / "private" / "identity_ca.key.pem");
  const KeyPtr key = NewKey();
  std::vector<std::pair<int, std::string>> extensions = {
      {NID_basic_constraints, "critical,CA:FALSE"},
      {NID_key_usage, "critical,digitalSignature,keyAgreement"},
      {NID_subject_key_identifier, "hash"},
      {NID_authority_key_identifier, "keyid"}};
  if (options.role == EnclaveRole::kServer) {
    std::string san = "DNS:localhost,IP:127.0.0.1,IP:::1";
    for (const std::string& h : options.hosts) {
      boost::system::error_code ec;
      boost::asio::ip::make_address(h, ec);
      san += (ec ? ",DNS:" : ",IP:") + h;
    }
    extensions.push_back({NID_subject_alt_name, san});
    extensions.push_back({NID_ext_key_usage, "serverAuth,clientAuth"});
  } else {
    extensions.push_back({NID_ext_key_usage, "clientAuth"});
  }
  const CertPtr cert = MakeCert(
      key.get(), {{"O", "vorex"}, {"OU", std::string(ToString(options.role))}, {"CN", name}},
      ca.get(), ca_key.get(), options.validity, extensions);
  const fs::path out = EnclaveDir(dir, name);
  WriteFile(out / "cert.pem", Pem(cert.get()));
  WriteFile(out / "key.pem", Pem(key.get()), true);
  const std::string permissions = Permissions(name, SubjectString(cert.get()), options);
  WriteFile(out / "permissions.xml", permissions);
  WriteFile(out / "permissions.p7s", SignSmime(permissions, ca.get(), ca_key.get()));
  WriteFile(out / "governance.p7s", ReadFile(dir / "enclaves" / "governance.p7s"));
  WriteFile(out / "identity_ca.cert.pem", ReadFile(dir / "public" / "identity_ca.cert.pem"));
  WriteFile(out / "permissions_ca.cert.pem", ReadFile(dir / "public" / "permissions_ca.cert.pem"));
}

}  // namespace vorex
