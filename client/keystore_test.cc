#include "client/keystore.h"

#include <gtest/gtest.h>
#include <openssl/bio.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <openssl/x509v3.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <sstream>

namespace vorex {
namespace {

namespace fs = std::filesystem;

class KeystoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vorex-keystore-" + std::to_string(::getpid()) + "-" +
                                        std::to_string(std::random_device{}()));
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

X509* LoadCert(const fs::path& file) {
  const std::string text = Read(file);
  BIO* bio = BIO_new_mem_buf(text.data(), static_cast<int>(text.size()));
  X509* cert = PEM_read_bio_X509(bio, nullptr, nullptr, nullptr);
  BIO_free(bio);
  return cert;
}

// The result of checking "cert" against the CA "ca" (X509_V_OK when it is trusted).
int Verify(const fs::path& ca_file, const fs::path& cert_file) {
  X509* ca = LoadCert(ca_file);
  X509* cert = LoadCert(cert_file);
  X509_STORE* store = X509_STORE_new();
  X509_STORE_add_cert(store, ca);
  X509_STORE_CTX* ctx = X509_STORE_CTX_new();
  X509_STORE_CTX_init(ctx, store, cert, nullptr);
  X509_verify_cert(ctx);
  const int result = X509_STORE_CTX_get_error(ctx);
  X509_STORE_CTX_free(ctx);
  X509_STORE_free(store);
  X509_free(cert);
  X509_free(ca);
  return result;
}

// Whether the S/MIME file verifies against the CA, and the content it signs.
std::pair<bool, std::string> VerifySmime(const fs::path& ca_file, const fs::path& p7s) {
  const std::string text = Read(p7s);
  BIO* in = BIO_new_mem_buf(text.data(), static_cast<int>(text.size()));
  BIO* content = nullptr;
  PKCS7* p7 = SMIME_read_PKCS7(in, &content);
  X509* ca = LoadCert(ca_file);
  X509_STORE* store = X509_STORE_new();
  X509_STORE_add_cert(store, ca);
  BIO* out = BIO_new(BIO_s_mem());
  const bool ok = p7 && PKCS7_verify(p7, nullptr, store, content, out, PKCS7_TEXT) == 1;
  char* data = nullptr;
  const long n = BIO_get_mem_data(out, &data);
  std::string signed_text(data, static_cast<size_t>(n));
  BIO_free(out);
  X509_STORE_free(store);
  X509_free(ca);
  PKCS7_free(p7);
  BIO_free(content);
  BIO_free(in);
  return {ok, signed_text};
}

std::string Subject(const fs::path& cert_file) {
  X509* cert = LoadCert(cert_file);
  char text[256];
  X509_NAME_oneline(X509_get_subject_name(cert), text, sizeof text);
  X509_free(cert);
  return text;
}

TEST_F(KeystoreTest, InitMakesTheSros2LayoutWithASignedGovernance) {
  InitKeystore(dir_, Validity{});
  for (const char* f :
       {"public/ca.cert.pem", "public/identity_ca.cert.pem", "public/permissions_ca.cert.pem",
        "private/ca.key.pem", "private/identity_ca.key.pem", "private/permissions_ca.key.pem",
        "enclaves/governance.xml", "enclaves/governance.p7s"}) {
    EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  }
  EXPECT_EQ(fs::status(dir_ / "private/ca.key.pem").permissions() & fs::perms::others_read,
            fs::perms::none);
  const auto [ok, text] =
      VerifySmime(dir_ / "public/permissions_ca.cert.pem", dir_ / "enclaves/governance.p7s");
  EXPECT_TRUE(ok);
  EXPECT_NE(text.find("<data_protection_kind>ENCRYPT</data_protection_kind>"), std::string::npos);
  EXPECT_NE(text.find("<allow_unauthenticated_participants>false"), std::string::npos);
}

TEST_F(KeystoreTest, ASecondInitIsRefusedUnlessForced) {
  InitKeystore(dir_, Validity{});
  EXPECT_THROW(InitKeystore(dir_, Validity{}), KeystoreError);
  EXPECT_NO_THROW(InitKeystore(dir_, Validity{}, true));
}

TEST_F(KeystoreTest, ARobotEnclaveIsSignedByTheCaAndNamesTheRobot) {
  InitKeystore(dir_, Validity{});
  AddEnclave(dir_, "robot7", EnclaveOptions{});
  const fs::path e = EnclaveDir(dir_, "robot7");
  for (const char* f : {"cert.pem", "key.pem", "governance.p7s", "permissions.p7s",
                        "permissions.xml", "identity_ca.cert.pem", "permissions_ca.cert.pem"}) {
    EXPECT_TRUE(fs::exists(e / f)) << f;
  }
  EXPECT_EQ(Verify(dir_ / "public/ca.cert.pem", e / "cert.pem"), X509_V_OK);
  EXPECT_EQ(Subject(e / "cert.pem"), "/O=vorex/OU=robot/CN=robot7");
  const auto [ok, permissions] = VerifySmime(e / "permissions_ca.cert.pem", e / "permissions.p7s");
  EXPECT_TRUE(ok);
  EXPECT_NE(permissions.find("<subject_name>CN=robot7,OU=robot,O=vorex</subject_name>"),
            std::string::npos)
      << permissions;
  EXPECT_NE(permissions.find("<topic>rt/robot7/scan</topic>"), std::string::npos);
  EXPECT_EQ(permissions.find("rt/robot8/"), std::string::npos);
  EXPECT_NE(permissions.find("<default>DENY</default>"), std::string::npos);
}

TEST_F(KeystoreTest, AnotherKeystoresCertificateIsNotTrusted) {
  InitKeystore(dir_ / "a", Validity{});
  InitKeystore(dir_ / "b", Validity{});
  AddEnclave(dir_ / "b", "robot0", EnclaveOptions{});
  EXPECT_NE(Verify(dir_ / "a/public/ca.cert.pem", EnclaveDir(dir_ / "b", "robot0") / "cert.pem"),
            X509_V_OK);
}

TEST_F(KeystoreTest, AValidityInThePastMakesAnExpiredCertificate) {
  InitKeystore(dir_, Validity{std::chrono::system_clock::now() - std::chrono::hours(24 * 400),
                              std::chrono::hours(24 * 800)});
  EnclaveOptions old;
  old.validity = {std::chrono::system_clock::now() - std::chrono::hours(48),
                  std::chrono::hours(24)};
  AddEnclave(dir_, "old", old);
  EXPECT_EQ(Verify(dir_ / "public/ca.cert.pem", EnclaveDir(dir_, "old") / "cert.pem"),
            X509_V_ERR_CERT_HAS_EXPIRED);
}

TEST_F(KeystoreTest, ServerCertificatesCarryTheirHostNames) {
  InitKeystore(dir_, Validity{});
  EnclaveOptions server;
  server.role = EnclaveRole::kServer;
  server.hosts = {"fleet.example.org", "10.1.2.3"};
  AddEnclave(dir_, "vorexd", server);
  X509* cert = LoadCert(EnclaveDir(dir_, "vorexd") / "cert.pem");
  EXPECT_EQ(X509_check_host(cert, "fleet.example.org", 0, 0, nullptr), 1);
  EXPECT_EQ(X509_check_host(cert, "localhost", 0, 0, nullptr), 1);
  EXPECT_EQ(X509_check_ip_asc(cert, "10.1.2.3", 0), 1);
  EXPECT_EQ(X509_check_ip_asc(cert, "127.0.0.1", 0), 1);
  EXPECT_NE(X509_check_host(cert, "other.example.org", 0, 0, nullptr), 1);
  X509_free(cert);
}

TEST_F(KeystoreTest, BadNamesAreRefused) {
  InitKeystore(dir_, Validity{});
  EXPECT_THROW(AddEnclave(dir_, "", EnclaveOptions{}), KeystoreError);
  EXPECT_THROW(AddEnclave(dir_, "../x", EnclaveOptions{}), KeystoreError);
  EXPECT_THROW(AddEnclave(dir_ / "missing", "robot0", EnclaveOptions{}), KeystoreError);
}

TEST(PermittedTopicsTest, ARobotMayUseOnlyItsOwnTopics) {
  const TopicPermissions p = PermittedTopics("robot1", EnclaveRole::kRobot);
  for (const std::string& t : p.publish) {
    EXPECT_TRUE(t.rfind("rt/robot1/", 0) == 0 || t.rfind("rt/vorex/", 0) == 0 ||
                t == "ros_discovery_info")
        << t;
  }
  for (const std::string& t : p.subscribe) {
    EXPECT_TRUE(t.rfind("rt/robot1/", 0) == 0 || t.rfind("rt/vorex/", 0) == 0 || t == "rt/map" ||
                t == "ros_discovery_info")
        << t;
  }
  EXPECT_EQ(PermittedTopics("x", EnclaveRole::kServer).publish, std::vector<std::string>{"*"});
}

}  // namespace
}  // namespace vorex
