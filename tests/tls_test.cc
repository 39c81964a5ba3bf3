// vorexd with TLS (issue 13), as a user runs it: keys made by `vorex keys` in the test's own
// directory, a real daemon on loopback (port 0) with --tls-cert/--tls-key/--tls-ca, real
// clients. Covers: a fleet over TLS equals `vorex sim`; no certificate, another CA's, an
// expired one, and robot_a's certificate registering robot_b are refused with a clear error
// and logged; the bytes on the wire (a recording proxy) carry neither the token nor any name;
// plaintext from loopback keeps the token rules, from another address it is refused unless
// allowed; a stalled handshake is closed by the hello timeout and counts as pending; repeated
// failures put the peer in its back-off; operators over TLS need an operator's certificate.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/write.hpp>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "client/robot_client.h"
#include "client/tcp_link.h"
#include "proto/framing.h"
#include "tests/daemon_process.h"
#include "tests/fleet_json.h"
#include "tests/open_scan.h"

namespace vorex {
namespace {

namespace fs = std::filesystem;
using testing::ChildProcess;
using testing::Daemon;
using testing::RunCommand;
using testing::TempDir;

// The keys of a test: keystore "ks" (server, robot0, robot1, robot_a, an expired "stale", an
// operator "op"), and keystore "other" (its own CA, with a robot0 of its own).
class TlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Keys("init " + ks().string());
    Keys("robot " + ks().string() + " robot0 robot1 robot_a");
    Keys("robot " + ks().string() + " stale --valid-from 2020-01-01 --days 1");
    Keys("operator " + ks().string() + " op");
    Keys("init " + other().string());
    Keys("robot " + other().string() + " robot0");
  }
  static void Keys(const std::string& args) {
    const auto [out, code] = RunCommand(std::string(VOREX_CLI) + " keys " + args + " 2>&1");
    ASSERT_EQ(code, 0) << args << "\n" << out;
  }
  fs::path ks() const { return dir_.path() / "ks"; }
  fs::path other() const { return dir_.path() / "other"; }
  std::string Enclave(const fs::path& store, const std::string& name, const char* file) const {
    return (store / "enclaves" / name / file).string();
  }
  TlsFiles RobotFiles(const fs::path& store, const std::string& name) const {
    return {Enclave(store, name, "cert.pem"), Enclave(store, name, "key.pem"),
            (ks() / "public" / "ca.cert.pem").string()};
  }
  std::vector<std::string> ServerFlags(std::vector<std::string> extra = {}) const {
    std::vector<std::string> args = {"--tls-cert", Enclave(ks(), "vorexd", "cert.pem"),
                                     "--tls-key",  Enclave(ks(), "vorexd", "key.pem"),
                                     "--tls-ca",   (ks() / "public" / "ca.cert.pem").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  std::string TlsUrl(const Daemon& d) const {
    return "tls://127.0.0.1:" + std::to_string(d.port());
  }

  TempDir dir_{"tls"};
};

wire::HelloInfo HelloFor(const std::string& name, const std::string& token = "") {
  wire::HelloInfo hello;
  hello.fleet_token = token;
  hello.robot_name = name;
  hello.start_pose = {0.0, 0.0, 0.0};
  hello.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
  return hello;
}

// Opens a link to "host:port" (TLS with "files" when set) and says Hello as "name": the error
// the client ends with, "" when it was welcomed.
std::string HelloError(const std::string& host, uint16_t port, const TlsFiles& files,
                       const std::string& name, const std::string& token = "") {
  try {
    TcpLinkOptions options;
    options.tls = files;
    RobotClient client(MakeTcpLink(host, port, options), std::chrono::seconds(10));
    client.Hello(HelloFor(name, token));
    client.Bye("test done");
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

// Waits up to 10 s for "text" in the daemon's log.
bool LogShows(Daemon& d, const std::string& text) {
  for (int i = 0; i < 100; ++i) {
    if (d.process().Log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

nlohmann::json RunJson(const std::string& args) { return testing::RunJson(VOREX_CLI, args); }
using testing::WithoutWall;

TEST_F(TlsTest, AFleetOverTlsIsTheInProcessEpisode) {
  Daemon d(dir_.path(), ServerFlags({"--strategy", "cost"}));
  const std::string episode = "--world office --robots 2 --seed 3 --schedule sync";
  const std::string tls = " --tls-cert '" + Enclave(ks(), "{robot}", "cert.pem") + "' --tls-key '" +
                          Enclave(ks(), "{robot}", "key.pem") + "' --tls-ca " +
                          (ks() / "public" / "ca.cert.pem").string();
  const nlohmann::json fleet = RunJson("fleet --server " + TlsUrl(d) + tls + " " + episode);
  const nlohmann::json sim = RunJson("sim --strategy cost " + episode);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_TRUE(fleet["success"].get<bool>());
  EXPECT_EQ(d.Stop(), 0);
  const std::string log = d.process().Log();
  EXPECT_NE(log.find("\"robot0\" joined episode"), std::string::npos) << log;
  EXPECT_NE(log.find("(tls 127.0.0.1:"), std::string::npos) << log;
}

TEST_F(TlsTest, ACertificateOfAnotherCaIsRefused) {
  Daemon d(dir_.path(), ServerFlags());
  const std::string error =
      HelloError("127.0.0.1", d.port(), RobotFiles(other(), "robot0"), "robot0");
  EXPECT_NE(error.find("the server refused the TLS session"), std::string::npos) << error;
  EXPECT_NE(error.find("unknown ca"), std::string::npos) << error;
  EXPECT_TRUE(LogShows(d,
                       "authentication refused: TLS handshake failed: certificate refused: "
                       "unable to get local issuer certificate"))
      << d.process().Log();
}

TEST_F(TlsTest, AnExpiredCertificateIsRefused) {
  Daemon d(dir_.path(), ServerFlags());
  const std::string error = HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "stale"), "stale");
  EXPECT_NE(error.find("certificate expired"), std::string::npos) << error;
  EXPECT_TRUE(LogShows(d, "certificate refused: certificate has expired")) << d.process().Log();
}

TEST_F(TlsTest, ARobotMayRegisterOnlyTheNameItsCertificateCarries) {
  Daemon d(dir_.path(), ServerFlags());
  const std::string error =
      HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "robot_a"), "robot_b");
  EXPECT_NE(error.find("BAD_TOKEN"), std::string::npos) << error;
  EXPECT_NE(error.find("certificate is robot \"robot_a\"'s"), std::string::npos) << error;
  EXPECT_TRUE(LogShows(d, "hello.robot_name: \"robot_b\"")) << d.process().Log();
  // Its own name it may, and without the token the server asks of plaintext robots.
  EXPECT_EQ(HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "robot_a"), "robot_a"), "");
}

TEST_F(TlsTest, AClientWithoutACertificateIsRefused) {
  Daemon d(dir_.path(), ServerFlags());
  namespace asio = boost::asio;
  asio::io_context io;
  asio::ssl::context context(asio::ssl::context::tls_client);
  context.load_verify_file((ks() / "public" / "ca.cert.pem").string());
  context.set_verify_mode(asio::ssl::verify_peer);
  asio::ssl::stream<asio::ip::tcp::socket> stream(io, context);
  stream.next_layer().connect({asio::ip::make_address("127.0.0.1"), d.port()});
  boost::system::error_code ec;
  stream.handshake(asio::ssl::stream_base::client, ec);
  if (!ec) {  // TLS 1.3: the server's verdict comes after the client's handshake
    wire::ClientMessage hello;
    *hello.mutable_hello() = wire::ToWire(HelloFor("robot0"));
    asio::write(stream, asio::buffer(wire::EncodeFrame(hello)), ec);
    char buffer[256];
    stream.read_some(asio::buffer(buffer), ec);
  }
  ASSERT_TRUE(ec);
  EXPECT_NE(ec.message().find("certificate required"), std::string::npos) << ec.message();
  EXPECT_TRUE(LogShows(d,
                       "authentication refused: TLS handshake failed: peer did not return a "
                       "certificate"))
      << d.process().Log();
}

TEST_F(TlsTest, RepeatedFailuresPutThePeerInItsBackoff) {
  Daemon d(dir_.path(), ServerFlags());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NE(HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "stale"), "stale"), "");
  }
  EXPECT_TRUE(LogShows(d, "3 failed authentications")) << d.process().Log();
  // Now even a good certificate is turned away before its handshake, until the back-off ends.
  const std::string error = HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "robot0"), "robot0");
  EXPECT_NE(error.find("TLS handshake failed"), std::string::npos) << error;
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  EXPECT_EQ(HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "robot0"), "robot0"), "");
}

// A TLS session of robot0 capped at "max_version" (0: none): the version negotiated, or 0 when
// the handshake failed; "welcomed": whether its Hello was answered with a Welcome.
int NegotiatedVersion(uint16_t port, const TlsFiles& files, int max_version, bool& welcomed) {
  namespace asio = boost::asio;
  asio::io_context io;
  asio::ssl::context context(asio::ssl::context::tls_client);
  if (max_version != 0) SSL_CTX_set_max_proto_version(context.native_handle(), max_version);
  context.use_certificate_chain_file(files.cert);
  context.use_private_key_file(files.key, asio::ssl::context::pem);
  context.load_verify_file(files.ca);
  context.set_verify_mode(asio::ssl::verify_peer);
  asio::ssl::stream<asio::ip::tcp::socket> stream(io, context);
  stream.next_layer().connect({asio::ip::make_address("127.0.0.1"), port});
  boost::system::error_code ec;
  stream.handshake(asio::ssl::stream_base::client, ec);
  welcomed = false;
  if (ec) return 0;
  const int version = SSL_version(stream.native_handle());
  wire::ClientMessage hello;
  *hello.mutable_hello() = wire::ToWire(HelloFor("robot0"));
  asio::write(stream, asio::buffer(wire::EncodeFrame(hello)), ec);
  wire::FrameDecoder decoder(1 << 20);
  char buffer[4096];
  while (!ec) {
    const size_t n = stream.read_some(asio::buffer(buffer), ec);
    decoder.Feed(std::string_view(buffer, n));
    const wire::FrameResult frame = decoder.Next();
    if (frame.status == wire::FrameStatus::kFrame) {
      welcomed = wire::ParseServerMessage(frame.body).message.has_welcome();
      break;
    }
  }
  return version;
}

TEST_F(TlsTest, Tls13ByDefaultTls12AtTheLeast) {
  Daemon d(dir_.path(), ServerFlags());
  bool welcomed = false;
  EXPECT_EQ(NegotiatedVersion(d.port(), RobotFiles(ks(), "robot0"), 0, welcomed), TLS1_3_VERSION);
  EXPECT_TRUE(welcomed);
  EXPECT_EQ(NegotiatedVersion(d.port(), RobotFiles(ks(), "robot0"), TLS1_2_VERSION, welcomed),
            TLS1_2_VERSION);
  EXPECT_TRUE(welcomed);  // and over 1.2 the client's certificate names it just the same
  EXPECT_EQ(NegotiatedVersion(d.port(), RobotFiles(ks(), "robot0"), TLS1_1_VERSION, welcomed), 0);
  EXPECT_FALSE(welcomed);
}

// A raw socket to the daemon.
int Connect(uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    throw std::runtime_error("connect failed");
  }
  return fd;
}

// Seconds until the server closes "fd" (reads until EOF), at most "limit".
double SecondsUntilClosed(int fd, double limit) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (waited > limit) return waited;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) > 0) {
      char buffer[256];
      if (::recv(fd, buffer, sizeof buffer, 0) <= 0) return waited;
    }
  }
}

TEST_F(TlsTest, AStalledHandshakeIsClosedWithinTheHelloTimeout) {
  Daemon d(dir_.path(), ServerFlags({"--hello-timeout", "1"}));
  const int fd = Connect(d.port());
  // The start of a ClientHello record, and nothing more.
  ASSERT_EQ(::send(fd, "\x16\x03\x01\x02", 4, MSG_NOSIGNAL), 4);
  const double closed_after = SecondsUntilClosed(fd, 10.0);
  EXPECT_GT(closed_after, 0.5);
  EXPECT_LT(closed_after, 3.0);
  ::close(fd);
}

TEST_F(TlsTest, HandshakesCountAgainstThePendingConnectionBudget) {
  const fs::path config = dir_.path() / "limits.yaml";
  std::ofstream(config) << "limits:\n  max_pending_connections: 2\n  hello_timeout_s: 60\n";
  Daemon d(dir_.path(), ServerFlags({"--config", config.string()}));
  std::vector<int> fds;
  for (int i = 0; i < 2; ++i) {
    fds.push_back(Connect(d.port()));
    ::send(fds.back(), "\x16\x03", 2, MSG_NOSIGNAL);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // A third makes room by closing the oldest stalled handshake, long before its hello timeout.
  fds.push_back(Connect(d.port()));
  EXPECT_LT(SecondsUntilClosed(fds[0], 5.0), 5.0);
  // And a robot still gets in.
  EXPECT_EQ(HelloError("127.0.0.1", d.port(), RobotFiles(ks(), "robot0"), "robot0"), "");
  for (const int fd : fds) ::close(fd);
}

// A TCP proxy on loopback that forwards one connection to "target" and records every byte.
class RecordingProxy {
 public:
  explicit RecordingProxy(uint16_t target) {
    listener_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::listen(listener_, 1) != 0) {
      throw std::runtime_error("proxy: cannot listen");
    }
    socklen_t len = sizeof addr;
    ::getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this, target] { Run(target); });
  }
  ~RecordingProxy() {
    stop_ = true;
    thread_.join();
    ::close(listener_);
  }
  uint16_t port() const { return port_; }
  std::string bytes() {
    std::lock_guard lock(mutex_);
    return bytes_;
  }

 private:
  void Run(uint16_t target) {
    pollfd p{listener_, POLLIN, 0};
    while (!stop_ && ::poll(&p, 1, 100) <= 0) {
    }
    if (stop_) return;
    const int client = ::accept(listener_, nullptr, nullptr);
    const int server = Connect(target);
    pollfd fds[2] = {{client, POLLIN, 0}, {server, POLLIN, 0}};
    bool open = true;
    while (open && !stop_) {
      if (::poll(fds, 2, 100) <= 0) continue;
      for (int i = 0; i < 2; ++i) {
        if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        char buffer[16384];
        const ssize_t n = ::recv(fds[i].fd, buffer, sizeof buffer, 0);
        if (n <= 0) {
          open = false;
          break;
        }
        {
          std::lock_guard lock(mutex_);
          bytes_.append(buffer, static_cast<size_t>(n));
        }
        ::send(fds[1 - i].fd, buffer, static_cast<size_t>(n), MSG_NOSIGNAL);
      }
    }
    ::close(client);
    ::close(server);
  }

  int listener_ = -1;
  uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex mutex_;
  std::string bytes_;
};

// A robot's short session through a recording proxy: Hello (with the token), an observation,
// a goal; the bytes both ways.
std::string RecordedSession(uint16_t server_port, const TlsFiles& files) {
  RecordingProxy proxy(server_port);
  {
    TcpLinkOptions options;
    options.tls = files;
    RobotClient client(MakeTcpLink("127.0.0.1", proxy.port(), options), std::chrono::seconds(20));
    const wire::WelcomeInfo welcome = client.Hello(HelloFor("robot0", "tok-7c1e9a-secret"));
    EXPECT_EQ(welcome.strategy, "cost");
    client.Observe(0.0, {0.0, 0.0, 0.0}, testing::OpenScan());
    client.RequestGoal(0.1);
    client.Bye("recorded");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return proxy.bytes();
}

TEST_F(TlsTest, TheWireCarriesNoPlaintextOfTheTokenOrAnyMessage) {
  // The control: without TLS the token, the name and the strategy are all on the wire.
  {
    Daemon plain(dir_.path(), {"--token", "tok-7c1e9a-secret", "--strategy", "cost"});
    const std::string bytes = RecordedSession(plain.port(), {});
    EXPECT_NE(bytes.find("tok-7c1e9a-secret"), std::string::npos);
    EXPECT_NE(bytes.find("robot0"), std::string::npos);
  }
  Daemon d(dir_.path(), ServerFlags({"--token", "tok-7c1e9a-secret", "--strategy", "cost"}));
  const std::string bytes = RecordedSession(d.port(), RobotFiles(ks(), "robot0"));
  ASSERT_GT(bytes.size(), 3000u);  // the handshake, a 720-beam scan, the goal
  EXPECT_EQ(bytes.find("tok-7c1e9a-secret"), std::string::npos);
  EXPECT_EQ(bytes.find("cost"), std::string::npos);
  EXPECT_EQ(bytes.find("recorded"), std::string::npos);  // the Bye's reason
  // "robot0" is in the certificates, which TLS 1.3 encrypts too.
  EXPECT_EQ(bytes.find("robot0"), std::string::npos);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x16);  // a TLS handshake record
}

TEST_F(TlsTest, PlaintextFromLoopbackKeepsTheTokenRules) {
  Daemon d(dir_.path(), ServerFlags({"--token", "T0K"}));
  EXPECT_EQ(HelloError("127.0.0.1", d.port(), {}, "plain0", "T0K"), "");
  const std::string error = HelloError("127.0.0.1", d.port(), {}, "plain1", "wrong");
  EXPECT_NE(error.find("BAD_TOKEN"), std::string::npos) << error;
}

// An IPv4 address of this machine that is not loopback, if it has one.
std::optional<std::string> NonLoopbackAddress() {
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return std::nullopt;
  std::optional<std::string> found;
  for (ifaddrs* a = list; a && !found; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || !(a->ifa_flags & IFF_UP)) continue;
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if ((ntohl(in->sin_addr.s_addr) >> 24) == 127) continue;
    char text[INET_ADDRSTRLEN];
    ::inet_ntop(AF_INET, &in->sin_addr, text, sizeof text);
    found = text;
  }
  ::freeifaddrs(list);
  return found;
}

// vorexd on every interface; its port.
uint16_t StartOnEveryInterface(std::optional<ChildProcess>& process, const fs::path& dir,
                               const std::vector<std::string>& flags) {
  std::vector<std::string> args = {"--listen", "0.0.0.0:0", "--no-dds", "--db",
                                   (dir / "every.db").string()};
  args.insert(args.end(), flags.begin(), flags.end());
  process.emplace(VOREXD, args, dir / "every.log");
  const std::optional<std::string> line = process->ReadLine(std::chrono::seconds(60));
  const std::string prefix = "listening tls://0.0.0.0:";
  if (!line || line->rfind(prefix, 0) != 0) throw std::runtime_error(process->Log());
  return static_cast<uint16_t>(std::stoi(line->substr(prefix.size())));
}

TEST_F(TlsTest, PlaintextFromAnotherAddressIsRefusedUnlessAllowed) {
  const std::optional<std::string> address = NonLoopbackAddress();
  if (!address) GTEST_SKIP() << "this machine has no non-loopback IPv4 address";
  {
    std::optional<ChildProcess> d;
    const uint16_t port = StartOnEveryInterface(d, dir_.path(), ServerFlags({"--token", "T0K"}));
    const std::string error = HelloError(*address, port, {}, "far0", "T0K");
    EXPECT_NE(error.find("BAD_TOKEN: plaintext: this server requires TLS"), std::string::npos)
        << error;
    // From loopback, the same server takes it.
    EXPECT_EQ(HelloError("127.0.0.1", port, {}, "near0", "T0K"), "");
    d->Signal(SIGTERM);
    EXPECT_EQ(d->Wait(), 0);
    EXPECT_NE(d->Log().find("authentication refused: plaintext"), std::string::npos) << d->Log();
  }
  std::optional<ChildProcess> d;
  const uint16_t port = StartOnEveryInterface(
      d, dir_.path(), ServerFlags({"--token", "T0K", "--tls-allow-plaintext"}));
  EXPECT_EQ(HelloError(*address, port, {}, "far1", "T0K"), "");
}

TEST_F(TlsTest, OperatorsOverTlsNeedAnOperatorsCertificate) {
  Daemon d(dir_.path(), ServerFlags());
  const std::string ca = " --tls-ca " + (ks() / "public" / "ca.cert.pem").string();
  const auto [out, code] =
      RunCommand(std::string(VOREX_CLI) + " ctl --server " + TlsUrl(d) + " --tls-cert " +
                 Enclave(ks(), "op", "cert.pem") + " --tls-key " + Enclave(ks(), "op", "key.pem") +
                 ca + " status 2>&1");
  EXPECT_EQ(code, 0) << out;
  const auto [refused, refused_code] =
      RunCommand(std::string(VOREX_CLI) + " ctl --server " + TlsUrl(d) + " --tls-cert " +
                 Enclave(ks(), "robot0", "cert.pem") + " --tls-key " +
                 Enclave(ks(), "robot0", "key.pem") + ca + " status 2>&1");
  EXPECT_EQ(refused_code, 1) << refused;
  EXPECT_NE(refused.find("is not an operator's"), std::string::npos) << refused;
}

TEST_F(TlsTest, TlsFlagsAreCheckedAtStart) {
  const auto [out, code] = RunCommand(std::string(VOREXD) + " --no-dds --listen 127.0.0.1:0 --db " +
                                      (dir_.path() / "x.db").string() + " --tls-cert " +
                                      Enclave(ks(), "vorexd", "cert.pem") + " --tls-key " +
                                      Enclave(ks(), "robot0", "key.pem") + " --tls-ca " +
                                      (ks() / "public" / "ca.cert.pem").string() + " 2>&1");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("--tls-key:"), std::string::npos) << out;
  EXPECT_NE(out.find("key values mismatch"), std::string::npos) << out;
  const auto [fleet, fleet_code] =
      RunCommand(std::string(VOREX_CLI) + " fleet --server tls://127.0.0.1:1 2>&1");
  EXPECT_EQ(fleet_code, 2) << fleet;
  EXPECT_NE(fleet.find("--tls-cert: missing"), std::string::npos) << fleet;
}

}  // namespace
}  // namespace vorex
