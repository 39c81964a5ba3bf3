#include "server/tcp_server.h"

#include <gtest/gtest.h>

namespace vorex {
namespace {

TEST(AdmitsPlaintextTest, AServerWithoutTlsTakesPlaintextFromAnywhere) {
  EXPECT_TRUE(AdmitsPlaintext(false, true, false));
  EXPECT_TRUE(AdmitsPlaintext(false, false, false));
}

TEST(AdmitsPlaintextTest, ATlsServerTakesPlaintextFromLoopbackOnly) {
  EXPECT_TRUE(AdmitsPlaintext(true, true, false));
  EXPECT_FALSE(AdmitsPlaintext(true, false, false));
}

TEST(AdmitsPlaintextTest, ATlsServerToldSoTakesPlaintextFromAnywhere) {
  EXPECT_TRUE(AdmitsPlaintext(true, false, true));
  EXPECT_TRUE(AdmitsPlaintext(true, true, true));
}

}  // namespace
}  // namespace vorex
