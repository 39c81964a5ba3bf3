#include "server/foxglove_ws.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/cell_grid.h"
#include "proto/ros2_messages.h"
#include "server/daemon_config.h"

namespace vorex {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using asio::ip::tcp;
using json = nlohmann::json;

// The server on an io_context thread of its own (as in vorexd); the test talks to it from the
// test thread: LiveView calls are posted to that thread (Run), clients connect over loopback.
class ServerThread {
 public:
  explicit ServerThread(FoxgloveWsConfig config, FoxgloveWsServer::Clock clock = {})
      : guard_(asio::make_work_guard(io_)) {
    config.host = "127.0.0.1";
    config.port = 0;
    server_ = std::make_unique<FoxgloveWsServer>(io_, config, std::move(clock));
    port_ = server_->endpoint().port();
    thread_ = std::thread([this] { io_.run(); });
  }
  // Runs "f" on the server's thread and waits for it.
  template <class F>
  auto Run(F f) {
    std::packaged_task<decltype(f())()> task(std::move(f));
    auto done = task.get_future();
    asio::post(io_, [&task] { task(); });
    return done.get();
  }
  ~ServerThread() {
    Run([this] {
      server_.reset();
      return 0;
    });
    guard_.reset();
    io_.stop();
    thread_.join();
  }
  FoxgloveWsServer& server() { return *server_; }
  uint16_t port() const { return port_; }

 private:
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  std::unique_ptr<FoxgloveWsServer> server_;
  std::thread thread_;
  uint16_t port_ = 0;
};

// Runs the asynchronous operation "start" begins on "io" for 10 s at most (then cancels it through
// "cancel"), so that a broken test fails instead of hanging.
template <class Start, class Cancel>
void RunFor10s(asio::io_context& io, Start start, Cancel cancel) {
  bool done = false;
  start([&done] { done = true; });
  io.restart();
  io.run_for(std::chrono::seconds(10));
  if (!done) {
    ADD_FAILURE() << "timed out";
    cancel();
    io.restart();
    io.run();
  }
}

// A Beast WebSocket client, synchronous.
class Client {
 public:
  // Connects and does the handshake; "ok()" says whether it was accepted, "response()" holds
  // the server's HTTP answer either way. "receive_buffer": SO_RCVBUF, to make a slow reader.
  explicit Client(uint16_t port, std::string target = "/",
                  std::optional<std::string> subprotocol = std::string(kFoxgloveSubprotocol),
                  std::optional<std::string> authorization = std::nullopt,
                  std::optional<int> receive_buffer = std::nullopt)
      : ws_(io_) {
    tcp::socket& socket = ws_.next_layer();
    socket.open(tcp::v4());
    if (receive_buffer) {
      socket.set_option(asio::socket_base::receive_buffer_size(*receive_buffer));
    }
    socket.connect({asio::ip::make_address("127.0.0.1"), port});
    ws_.set_option(websocket::stream_base::decorator([=](websocket::request_type& request) {
      if (subprotocol) request.set(http::field::sec_websocket_protocol, *subprotocol);
      if (authorization) request.set(http::field::authorization, *authorization);
    }));
    ws_.read_message_max(64 * 1024 * 1024);
    beast::error_code ec;
    ws_.handshake(response_, "127.0.0.1:" + std::to_string(port), target, ec);
    ok_ = !ec;
  }
  bool ok() const { return ok_; }
  const websocket::response_type& response() const { return response_; }

  // The next message: text (JSON) or binary.
  struct Message {
    bool text = false;
    std::string data;
    beast::error_code error;
  };
  Message Read() {
    beast::flat_buffer buffer;
    Message m;
    RunFor10s(
        io_,
        [&](auto finished) {
          ws_.async_read(buffer, [&m, finished](beast::error_code ec, size_t) {
            m.error = ec;
            finished();
          });
        },
        [&] { ws_.next_layer().cancel(); });
    if (m.error) return m;
    m.text = ws_.got_text();
    m.data = beast::buffers_to_string(buffer.data());
    return m;
  }
  json ReadJson() {
    const Message m = Read();
    EXPECT_FALSE(m.error) << m.error.message();
    EXPECT_TRUE(m.text);
    return json::parse(m.data, nullptr, false);
  }
  // The next text message whose op is "op" (skipping others).
  json ReadOp(const std::string& op) {
    for (int i = 0; i < 100; ++i) {
      const Message m = Read();
      if (m.error) {
        ADD_FAILURE() << "waiting for " << op << ": " << m.error.message();
        return {};
      }
      if (!m.text) continue;
      json j = json::parse(m.data, nullptr, false);
      if (j.value("op", "") == op) return j;
    }
    ADD_FAILURE() << "no " << op;
    return {};
  }
  // The next message-data frame: its subscription, receive stamp and payload.
  struct Data {
    uint32_t subscription = 0;
    uint64_t receive_ns = 0;
    std::vector<uint8_t> payload;
  };
  std::optional<Data> ReadData() {
    for (int i = 0; i < 100000; ++i) {
      const Message m = Read();
      if (m.error) return std::nullopt;
      if (m.text) continue;
      EXPECT_GE(m.data.size(), 13u);
      EXPECT_EQ(static_cast<uint8_t>(m.data[0]), 0x01);
      Data d;
      std::memcpy(&d.subscription, m.data.data() + 1, 4);
      std::memcpy(&d.receive_ns, m.data.data() + 5, 8);
      d.payload.assign(m.data.begin() + 13, m.data.end());
      return d;
    }
    return std::nullopt;
  }
  void Send(const json& j) { ws_.write(asio::buffer(j.dump())); }
  void SendText(const std::string& s) {
    ws_.text(true);
    ws_.write(asio::buffer(s));
  }
  void SendBinary(const std::string& s) {
    ws_.binary(true);
    ws_.write(asio::buffer(s));
    ws_.text(true);
  }
  void Subscribe(uint32_t id, uint32_t channel) {
    Send({{"op", "subscribe"}, {"subscriptions", {{{"id", id}, {"channelId", channel}}}}});
  }
  websocket::close_reason close_reason() const { return ws_.reason(); }

  // serverInfo, then the advertise of the channels present: topic -> channel.
  std::map<std::string, json> Greeting() {
    const json info = ReadJson();
    EXPECT_EQ(info.value("op", ""), "serverInfo");
    const json advertise = ReadJson();
    EXPECT_EQ(advertise.value("op", ""), "advertise");
    std::map<std::string, json> channels;
    for (const json& c : advertise["channels"]) channels[c["topic"]] = c;
    return channels;
  }

 private:
  asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
  websocket::response_type response_;
  bool ok_ = false;
};

// The HTTP status a WebSocket upgrade request gets (the refusals' answer; Beast's client drops
// the response when the upgrade is declined).
http::status UpgradeStatus(
    uint16_t port, const std::string& target,
    std::optional<std::string> subprotocol = std::string(kFoxgloveSubprotocol),
    std::optional<std::string> authorization = std::nullopt) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect({asio::ip::make_address("127.0.0.1"), port});
  stream.expires_after(std::chrono::seconds(10));
  http::request<http::empty_body> request(http::verb::get, target, 11);
  request.set(http::field::host, "127.0.0.1");
  request.set(http::field::upgrade, "websocket");
  request.set(http::field::connection, "upgrade");
  request.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  request.set(http::field::sec_websocket_version, "13");
  if (subprotocol) request.set(http::field::sec_websocket_protocol, *subprotocol);
  if (authorization) request.set(http::field::authorization, *authorization);
  http::write(stream, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  beast::error_code ec;
  RunFor10s(
      io,
      [&](auto finished) {
        http::async_read(stream, buffer, response, [&ec, finished](beast::error_code e, size_t) {
          ec = e;
          finished();
        });
      },
      [&] { stream.cancel(); });
  EXPECT_FALSE(ec) << ec.message();
  return response.result();
}

FoxgloveWsConfig Config() {
  FoxgloveWsConfig c;
  c.map_interval_s = 0.0;
  return c;
}

LaserScan Scan(int beams, float range) {
  LaserScan s;
  s.angle_min = -M_PI;
  s.angle_increment = 2.0 * M_PI / beams;
  s.range_min = 0.1;
  s.range_max = 5.0;
  s.ranges.assign(static_cast<size_t>(beams), range);
  return s;
}

const LiveView::MapSource& NoMap() {
  static const LiveView::MapSource source = []() -> const OccupancyGrid& {
    ADD_FAILURE() << "the map was asked for";
    static const OccupancyGrid empty(GridGeometry(0.1, {0.0, 0.0}, {1, 1}));
    return empty;
  };
  return source;
}

uint64_t NowNs() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

TEST(FoxgloveWsTest, HandshakeSelectsTheSubprotocolThenSendsServerInfoAndAdvertise) {
  ServerThread s(Config());
  Client c(s.port());
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(std::string(c.response()[http::field::sec_websocket_protocol]),
            "foxglove.websocket.v1");
  const json info = c.ReadJson();
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "vorexd");
  EXPECT_TRUE(info["capabilities"].is_array());
  const json advertise = c.ReadJson();
  ASSERT_EQ(advertise["op"], "advertise");
  std::set<std::string> topics;
  for (const json& ch : advertise["channels"]) {
    topics.insert(ch["topic"].get<std::string>());
    EXPECT_EQ(ch["encoding"], "cdr");
    EXPECT_EQ(ch["schemaEncoding"], "ros2msg");
    EXPECT_EQ(ch["schema"], ros2::Ros2MsgDefinition(ch["schemaName"].get<std::string>()));
  }
  EXPECT_EQ(topics, (std::set<std::string>{"/map", "/vorex/metrics", "/tf"}));
}

TEST(FoxgloveWsTest, RefusesAClientThatDoesNotOfferTheSubprotocol) {
  ServerThread s(Config());
  Client none(s.port(), "/", std::nullopt);
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(UpgradeStatus(s.port(), "/", std::nullopt), http::status::bad_request);
  EXPECT_EQ(UpgradeStatus(s.port(), "/"), http::status::switching_protocols);
  Client other(s.port(), "/", "other.protocol.v2");
  EXPECT_FALSE(other.ok());
  Client among(s.port(), "/", "other.protocol.v2, foxglove.websocket.v1");
  EXPECT_TRUE(among.ok()) << "one of several offered";
}

TEST(FoxgloveWsTest, RobotChannelsAreAdvertisedOnJoinAndUnadvertisedOnLeave) {
  ServerThread s(Config());
  Client c(s.port());
  ASSERT_TRUE(c.ok());
  c.Greeting();
  s.Run([&] { s.server().OnRobotJoined(RobotId(0), "alpha"); });
  const json advertise = c.ReadOp("advertise");
  std::map<std::string, std::string> types;
  std::vector<uint32_t> ids;
  for (const json& ch : advertise["channels"]) {
    types[ch["topic"]] = ch["schemaName"];
    ids.push_back(ch["id"]);
  }
  EXPECT_EQ(types, (std::map<std::string, std::string>{
                       {"/alpha/pose", "geometry_msgs/msg/PoseStamped"},
                       {"/alpha/path", "nav_msgs/msg/Path"},
                       {"/alpha/goal_pose", "geometry_msgs/msg/PoseStamped"},
                       {"/alpha/cell", "geometry_msgs/msg/PolygonStamped"},
                       {"/alpha/cell_grid", "nav_msgs/msg/OccupancyGrid"},
                       {"/alpha/scan", "sensor_msgs/msg/LaserScan"}}));
  EXPECT_EQ(s.Run([&] { return s.server().channel_count(); }), 9);
  s.Run([&] { s.server().OnRobotLeft(RobotId(0)); });
  const json unadvertise = c.ReadOp("unadvertise");
  EXPECT_EQ(unadvertise["channelIds"].get<std::vector<uint32_t>>(), ids);
  EXPECT_EQ(s.Run([&] { return s.server().channel_count(); }), 3);

  // A viewer that connects later sees only the channels present.
  s.Run([&] { s.server().OnRobotJoined(RobotId(1), "beta"); });
  Client late(s.port());
  const auto channels = late.Greeting();
  EXPECT_TRUE(channels.count("/beta/pose"));
  EXPECT_FALSE(channels.count("/alpha/pose"));
}

TEST(FoxgloveWsTest, ASubscribedPoseArrivesAsMessageDataWithTheSameCdrAsTheExport) {
  ServerThread s(Config());
  Client c(s.port());
  ASSERT_TRUE(c.ok());
  c.Greeting();
  s.Run([&] { s.server().OnRobotJoined(RobotId(3), "r3"); });
  std::map<std::string, uint32_t> ids;
  const json advertise = c.ReadOp("advertise");
  for (const json& ch : advertise["channels"]) ids[ch["topic"]] = ch["id"];
  c.Subscribe(7, ids.at("/r3/pose"));
  c.Subscribe(8, ids.at("/r3/scan"));
  const uint64_t before = NowNs();
  const Pose2 pose{1.5, -2.0, 0.5};
  const LaserScan scan = Scan(90, 2.0f);
  // The subscriptions are in once the server answers a later message (in order on one
  // connection); a status warning for an unknown op is that answer.
  c.Send({{"op", "ping-for-test"}});
  c.ReadOp("status");
  s.Run([&] { s.server().OnPose(RobotId(3), 12.25, pose, scan); });
  const std::optional<Client::Data> p = c.ReadData();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->subscription, 7u);
  EXPECT_GE(p->receive_ns, before);
  EXPECT_LE(p->receive_ns, NowNs());
  const ros2::PoseStamped expected{{ros2::TimeOfNs(12'250'000'000ull), "map"}, ros2::PoseOf(pose)};
  EXPECT_EQ(p->payload, ros2::EncodePoseStamped(expected));
  const std::optional<Client::Data> sc = c.ReadData();
  ASSERT_TRUE(sc);
  EXPECT_EQ(sc->subscription, 8u);
  EXPECT_EQ(sc->payload,
            ros2::EncodeLaserScan({ros2::TimeOfNs(12'250'000'000ull), "r3/base_link"}, scan));
  // Unsubscribed: nothing more is encoded for the pose.
  c.Send({{"op", "unsubscribe"}, {"subscriptionIds", {7, 8}}});
  c.Send({{"op", "ping-for-test"}});
  c.ReadOp("status");
  const int64_t encoded = s.Run([&] { return s.server().encoded_messages(); });
  s.Run([&] { s.server().OnPose(RobotId(3), 13.0, pose, scan); });
  EXPECT_EQ(s.Run([&] { return s.server().encoded_messages(); }), encoded);
}

TEST(FoxgloveWsTest, NothingIsEncodedAndNoMapIsMadeWithoutASubscriber) {
  ServerThread s(Config());
  Client c(s.port());
  ASSERT_TRUE(c.ok());
  c.Greeting();
  s.Run([&] {
    FoxgloveWsServer& v = s.server();
    v.OnRobotJoined(RobotId(0), "a");
    for (int i = 0; i < 100; ++i) {
      v.OnPose(RobotId(0), i * 0.1, {i * 0.1, 0.0, 0.0}, Scan(720, 3.0f));
    }
    const std::vector<Point2> cell = {{0, 0}, {1, 0}, {1, 1}};
    v.OnDecision(RobotId(0), 10.0, Pose2{2.0, 0.0, 0.0}, DecisionCell::Euclidean(cell), {});
    v.OnDecision(RobotId(0), 11.0, Pose2{2.0, 0.0, 0.0}, DecisionCell::Geodesic({{1, 1}}),
                 GridGeometry(0.1, {0, 0}, {4, 4}));
    v.OnRound(10.0, 1, NoMap());
  });
  EXPECT_EQ(s.Run([&] { return s.server().encoded_messages(); }), 0);
}

TEST(FoxgloveWsTest, ANewSubscriberGetsTheLatestPosePathGoalAndCellAtOnce) {
  ServerThread s(Config());
  const std::vector<Point2> cell = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  s.Run([&] {
    FoxgloveWsServer& v = s.server();
    v.OnRobotJoined(RobotId(0), "a");
    for (int i = 0; i <= 10; ++i) v.OnPose(RobotId(0), i * 0.5, {i * 0.2, 0.0, 0.0}, Scan(8, 1));
    v.OnDecision(RobotId(0), 5.0, Pose2{3.0, 1.0, 0.25}, DecisionCell::Euclidean(cell), {});
  });
  Client c(s.port());
  const auto channels = c.Greeting();
  uint32_t sub = 0;
  std::map<uint32_t, std::string> topic_of;
  for (const std::string topic : {"/a/pose", "/a/path", "/a/goal_pose", "/a/cell"}) {
    c.Subscribe(sub, channels.at(topic)["id"]);
    topic_of[sub++] = topic;
  }
  std::map<std::string, std::vector<uint8_t>> got;
  for (int i = 0; i < 4; ++i) {
    const std::optional<Client::Data> d = c.ReadData();
    ASSERT_TRUE(d);
    got[topic_of.at(d->subscription)] = d->payload;
  }
  EXPECT_EQ(got["/a/pose"], ros2::EncodePoseStamped({{ros2::TimeOfNs(5'000'000'000ull), "map"},
                                                     ros2::PoseOf({2.0, 0.0, 0.0})}));
  EXPECT_EQ(got["/a/goal_pose"], ros2::EncodePoseStamped({{ros2::TimeOfNs(5'000'000'000ull), "map"},
                                                          ros2::PoseOf({3.0, 1.0, 0.25})}));
  EXPECT_EQ(got["/a/cell"],
            ros2::EncodePolygonStamped({ros2::TimeOfNs(5'000'000'000ull), "map"}, cell));
  // The path: every pose 0.2 m apart is kept (kPathStepM 0.05 m).
  std::vector<ros2::PoseStamped> path;
  for (int i = 0; i <= 10; ++i) {
    path.push_back({{ros2::TimeOfNs(static_cast<uint64_t>(i) * 500'000'000ull), "map"},
                    ros2::PoseOf({i * 0.2, 0.0, 0.0})});
  }
  EXPECT_EQ(got["/a/path"], ros2::EncodePath({ros2::TimeOfNs(5'000'000'000ull), "map"}, path));
}

TEST(FoxgloveWsTest, AGeodesicCellIsPublishedAsAnOccupancyGridOfItsMapCells) {
  ServerThread s(Config());
  const GridGeometry map(0.5, {-1.0, -2.0}, {8, 6});
  const DecisionCell first = DecisionCell::Geodesic({{2, 1}, {3, 1}, {5, 3}});
  s.Run([&] {
    s.server().OnRobotJoined(RobotId(0), "a");
    s.server().OnDecision(RobotId(0), 5.0, Pose2{3.0, 1.0, 0.25}, first, map);
  });
  Client c(s.port());
  const auto channels = c.Greeting();
  // A late subscriber gets the last cell at once, as the MCAP export encodes it.
  c.Subscribe(4, channels.at("/a/cell_grid")["id"]);
  c.Subscribe(5, channels.at("/a/cell")["id"]);
  std::map<uint32_t, std::vector<uint8_t>> got;
  for (int i = 0; i < 2; ++i) {
    const std::optional<Client::Data> d = c.ReadData();
    ASSERT_TRUE(d);
    got[d->subscription] = d->payload;
  }
  const ros2::Header at5{ros2::TimeOfNs(5'000'000'000ull), "map"};
  EXPECT_EQ(got[4], ros2::EncodeOccupancyGrid(at5, *CellGridOf(first.runs, map)));
  EXPECT_EQ(got[5], ros2::EncodePolygonStamped(at5, {}));  // no Euclidean cell
  // A geodesic cell of no map cell sends no grid; the next one is sent as it is decided.
  const DecisionCell next = DecisionCell::Geodesic({{7, 5}});
  s.Run([&] {
    s.server().OnDecision(RobotId(0), 6.0, std::nullopt, DecisionCell::Geodesic({}), map);
    s.server().OnDecision(RobotId(0), 7.0, std::nullopt, next, map);
  });
  std::vector<std::pair<uint32_t, std::vector<uint8_t>>> later;
  for (int i = 0; i < 3; ++i) {
    const std::optional<Client::Data> d = c.ReadData();
    ASSERT_TRUE(d);
    later.emplace_back(d->subscription, d->payload);
  }
  const ros2::Header at7{ros2::TimeOfNs(7'000'000'000ull), "map"};
  EXPECT_EQ(later[0].first, 5u);  // the empty polygon at 6 s
  EXPECT_EQ(later[1].first, 5u);  // and at 7 s
  EXPECT_EQ(later[2],
            std::make_pair(4u, ros2::EncodeOccupancyGrid(at7, *CellGridOf(next.runs, map))));
}

TEST(FoxgloveWsTest, TheMapIsSentAtMostOncePerIntervalAndOnlyWhenSubscribed) {
  std::chrono::steady_clock::time_point now{};
  FoxgloveWsConfig config = Config();
  config.map_interval_s = 1.0;
  ServerThread s(config, [&now] { return now; });
  const OccupancyGrid grid(GridGeometry(0.5, {-1.0, -2.0}, {4, 3}));
  int made = 0;
  const LiveView::MapSource source = [&]() -> const OccupancyGrid& {
    ++made;
    return grid;
  };
  Client c(s.port());
  const auto channels = c.Greeting();
  c.Subscribe(1, channels.at("/map")["id"]);
  c.Send({{"op", "ping-for-test"}});
  c.ReadOp("status");
  s.Run([&] {
    s.server().OnRound(1.0, 1, source);  // the first map a subscriber waits for: sent
    now += std::chrono::milliseconds(500);
    s.server().OnRound(2.0, 2, source);  // 0.5 s later: not yet
    now += std::chrono::milliseconds(600);
    s.server().OnRound(3.0, 3, source);  // 1.1 s after the first: sent
  });
  EXPECT_EQ(made, 2);
  const std::optional<Client::Data> first = c.ReadData();
  const std::optional<Client::Data> second = c.ReadData();
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->payload,
            ros2::EncodeOccupancyGrid({ros2::TimeOfNs(1'000'000'000), "map"}, grid));
  EXPECT_EQ(second->payload,
            ros2::EncodeOccupancyGrid({ros2::TimeOfNs(3'000'000'000), "map"}, grid));
  // The episode's end sends the final map whatever the interval.
  s.Run([&] { s.server().OnEpisodeEnded(3.5, 3, source, 0.25); });
  EXPECT_EQ(made, 3);
  const std::optional<Client::Data> last = c.ReadData();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->payload, ros2::EncodeOccupancyGrid({ros2::TimeOfNs(3'500'000'000), "map"}, grid));
  // A late subscriber gets the last map at once.
  Client late(s.port());
  late.Subscribe(5, late.Greeting().at("/map")["id"]);
  const std::optional<Client::Data> cached = late.ReadData();
  ASSERT_TRUE(cached);
  EXPECT_EQ(cached->subscription, 5u);
  EXPECT_EQ(cached->payload, last->payload);
}

TEST(FoxgloveWsTest, MetricsCarryStepCoverageAndTheReportedOverlapAtTheEnd) {
  ServerThread s(Config());
  const OccupancyGrid grid(GridGeometry(1.0, {0.0, 0.0}, {2, 2}),
                           std::vector<int8_t>{0, 100, -1, -1});  // 2 of 4 cells known
  const LiveView::MapSource source = [&]() -> const OccupancyGrid& { return grid; };
  Client c(s.port());
  const auto channels = c.Greeting();
  c.Subscribe(2, channels.at("/vorex/metrics")["id"]);
  c.Send({{"op", "ping-for-test"}});
  c.ReadOp("status");
  s.Run([&] {
    s.server().OnRound(4.0, 3, source);
    s.server().OnEpisodeEnded(5.0, 4, source, 0.125);
  });
  const std::optional<Client::Data> round = c.ReadData();
  const std::optional<Client::Data> end = c.ReadData();
  ASSERT_TRUE(round && end);
  ros2::ExplorationMetrics m{3, 0.5, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_EQ(round->payload,
            ros2::EncodeExplorationMetrics({ros2::TimeOfNs(4'000'000'000), "map"}, m))
      << "overlap is NaN while the episode runs";
  m = {4, 0.5, 0.125};
  EXPECT_EQ(end->payload,
            ros2::EncodeExplorationMetrics({ros2::TimeOfNs(5'000'000'000), "map"}, m));
}

TEST(FoxgloveWsTest, ASlowViewerLosesOldMessagesAndItsQueueStaysBounded) {
  FoxgloveWsConfig config = Config();
  config.max_queued_bytes = 64 * 1024;
  config.max_queued_per_subscription = 4;
  ServerThread s(config);
  Client c(s.port(), "/", std::string(kFoxgloveSubprotocol), std::nullopt, 4096);
  c.Greeting();
  s.Run([&] { s.server().OnRobotJoined(RobotId(0), "a"); });
  std::map<std::string, uint32_t> ids;
  const json advertise = c.ReadOp("advertise");
  for (const json& ch : advertise["channels"]) ids[ch["topic"]] = ch["id"];
  c.Subscribe(1, ids.at("/a/pose"));
  c.Subscribe(2, ids.at("/a/scan"));
  c.Send({{"op", "ping-for-test"}});
  c.ReadOp("status");
  // The viewer reads nothing while 20000 poses and scans (about 60 MB) are published.
  constexpr int kPoses = 20000;
  const LaserScan scan = Scan(720, 2.5f);
  s.Run([&] {
    for (int i = 0; i < kPoses; ++i) {
      s.server().OnPose(RobotId(0), i * 0.1, {i * 0.001, 0.0, 0.0}, scan);
    }
  });
  EXPECT_GT(s.Run([&] { return s.server().dropped_messages(); }), 0);
  EXPECT_LE(s.Run([&] { return s.server().queued_bytes(); }), config.max_queued_bytes);
  // Now it reads: it gets fewer poses than were published, in order, ending with the last.
  int poses = 0;
  double last_x = -1.0;
  for (;;) {
    const std::optional<Client::Data> d = c.ReadData();
    ASSERT_TRUE(d) << "the last pose never came";
    if (d->subscription != 1) continue;
    ++poses;
    double x = 0.0;
    std::memcpy(&x, d->payload.data() + 4 + 8 + 8, sizeof x);  // after header (stamp, "map")
    EXPECT_GT(x, last_x);
    last_x = x;
    if (std::abs(x - (kPoses - 1) * 0.001) < 1e-9) break;
  }
  EXPECT_LT(poses, kPoses);
  EXPECT_EQ(s.Run([&] { return s.server().viewer_count(); }), 1) << "slow, not dropped";
}

TEST(FoxgloveWsTest, RefusesANonLoopbackBindWithoutAToken) {
  asio::io_context io;
  FoxgloveWsConfig config;
  config.host = "0.0.0.0";
  config.port = 0;
  EXPECT_THROW(FoxgloveWsServer(io, config), FoxgloveWsConfigError);
  config.host = "::";
  EXPECT_THROW(FoxgloveWsServer(io, config), FoxgloveWsConfigError);
  config.host = "localhost";
  EXPECT_THROW(FoxgloveWsServer(io, config), FoxgloveWsConfigError) << "an IP address is needed";
  config.host = "127.0.0.1";
  config.max_viewers = 0;
  EXPECT_THROW(FoxgloveWsServer(io, config), FoxgloveWsConfigError);
}

TEST(FoxgloveWsTest, TheWsConfigurationSectionSetsTheLiveView) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vorex-ws-config-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto load = [&](const std::string& yaml) {
    const std::filesystem::path file = dir / "vorexd.yaml";
    std::ofstream(file) << yaml;
    return LoadDaemonConfig(file);
  };
  EXPECT_FALSE(load("db: x.db\n").ws) << "off unless set";
  const DaemonConfig c = load(
      "ws:\n  listen: 127.0.0.1:9001\n  token: t\n  max_viewers: 3\n"
      "  max_queued_bytes: 100000\n  max_queued_per_subscription: 2\n  map_interval_s: 0.5\n");
  ASSERT_TRUE(c.ws);
  EXPECT_EQ(c.ws->host, "127.0.0.1");
  EXPECT_EQ(c.ws->port, 9001);
  EXPECT_EQ(c.ws->token, "t");
  EXPECT_EQ(c.ws->max_viewers, 3);
  EXPECT_EQ(c.ws->max_queued_bytes, 100000u);
  EXPECT_EQ(c.ws->max_queued_per_subscription, 2);
  EXPECT_EQ(c.ws->map_interval_s, 0.5);
  EXPECT_THROW(load("ws:\n  token: t\n"), ConfigError) << "listen is required";
  EXPECT_THROW(load("ws:\n  listen: 127.0.0.1:1\n  colour: red\n"), ConfigError);
  EXPECT_THROW(load("ws:\n  listen: 127.0.0.1:99999\n"), ConfigError);
  EXPECT_THROW(load("ws:\n  listen: 127.0.0.1:1\n  max_queued_bytes: 10\n"), ConfigError);
  FoxgloveWsConfig from_flag;
  ParseWsListen("[::1]:0", from_flag, "--ws-listen");
  EXPECT_EQ(from_flag.host, "::1");
  EXPECT_NO_THROW(FoxgloveWsServer::Check(from_flag));
  std::filesystem::remove_all(dir);
}

TEST(FoxgloveWsTest, WithATokenEveryViewerMustPresentIt) {
  FoxgloveWsConfig config = Config();
  config.token = "s3cret/+";
  ServerThread s(config);
  Client none(s.port());
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(UpgradeStatus(s.port(), "/"), http::status::unauthorized);
  Client wrong(s.port(), "/?token=guess");
  EXPECT_FALSE(wrong.ok());
  EXPECT_EQ(UpgradeStatus(s.port(), "/?token=guess"), http::status::unauthorized);
  EXPECT_EQ(UpgradeStatus(s.port(), "/", std::string(kFoxgloveSubprotocol), "Bearer guess"),
            http::status::unauthorized);
  Client query(s.port(), "/?a=1&token=s3cret%2F%2B");
  EXPECT_TRUE(query.ok()) << "the token in the URL's query, percent-encoded";
  Client header(s.port(), "/", std::string(kFoxgloveSubprotocol), "Bearer s3cret/+");
  EXPECT_TRUE(header.ok()) << "the token as a bearer header";
}

TEST(FoxgloveWsTest, GarbageIsAnsweredOrClosedAndTheServerGoesOn) {
  FoxgloveWsConfig config = Config();
  config.max_client_message_bytes = 4096;
  ServerThread s(config);
  // Bytes that are not HTTP: the connection is closed.
  {
    asio::io_context io;
    tcp::socket socket(io);
    socket.connect({asio::ip::make_address("127.0.0.1"), s.port()});
    asio::write(socket, asio::buffer(std::string("\x16\x03\x01\xff\x00garbage\r\n\r\n", 16)));
    std::string answer;
    beast::error_code ec;
    RunFor10s(
        io,
        [&](auto finished) {
          asio::async_read(socket, asio::dynamic_buffer(answer),
                           [&ec, finished](beast::error_code e, size_t) {
                             ec = e;
                             finished();
                           });
        },
        [&] { socket.cancel(); });
    EXPECT_EQ(ec, asio::error::eof) << "closed, answered: " << answer;
  }
  // Plain HTTP, no upgrade: 426.
  {
    asio::io_context io;
    beast::tcp_stream stream(io);
    stream.connect({asio::ip::make_address("127.0.0.1"), s.port()});
    http::request<http::empty_body> request(http::verb::get, "/", 11);
    request.set(http::field::host, "127.0.0.1");
    http::write(stream, request);
    beast::flat_buffer buffer;
    http::response<http::string_body> response;
    http::read(stream, buffer, response);
    EXPECT_EQ(response.result(), http::status::upgrade_required);
    EXPECT_NE(response.body().find("Foxglove"), std::string::npos);
  }
  // After the handshake: each of these gets a status error and a close with 1008.
  for (const auto& [what, send] : std::vector<std::pair<std::string, std::function<void(Client&)>>>{
           {"not JSON", [](Client& c) { c.SendText("{not json"); }},
           {"no op", [](Client& c) { c.SendText("{\"subscriptions\": []}"); }},
           {"an array", [](Client& c) { c.SendText("[1, 2, 3]"); }},
           {"binary", [](Client& c) { c.SendBinary(std::string("\x01\x00\x00\x00\x00zz", 7)); }},
           {"deep", [](Client& c) { c.SendText(std::string(1000, '[') + std::string(1000, ']')); }},
       }) {
    Client c(s.port());
    ASSERT_TRUE(c.ok()) << what;
    c.Greeting();
    send(c);
    const json status = c.ReadOp("status");
    EXPECT_EQ(status["level"], 2) << what;
    const Client::Message end = c.Read();
    EXPECT_EQ(end.error, websocket::error::closed) << what << ": " << end.error.message();
    EXPECT_EQ(c.close_reason().code, websocket::close_code::policy_error) << what;
  }
  // A message over the limit: Beast closes with 1009.
  {
    Client c(s.port());
    c.Greeting();
    c.SendText("{\"op\": \"subscribe\", \"x\": \"" + std::string(8000, 'x') + "\"}");
    Client::Message end;
    do {
      end = c.Read();
    } while (!end.error);
    EXPECT_EQ(c.close_reason().code, websocket::close_code::too_big);
  }
  // Wrong shapes inside a known op are answered, and the connection stays.
  {
    Client c(s.port());
    c.Greeting();
    c.Send({{"op", "subscribe"}, {"subscriptions", {{{"id", -1}, {"channelId", 1}}}}});
    EXPECT_EQ(c.ReadOp("status")["level"], 2);
    c.Send({{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 999}}}}});
    EXPECT_EQ(c.ReadOp("status")["level"], 1);
    c.Send({{"op", "unsubscribe"}, {"subscriptionIds", "all"}});
    EXPECT_EQ(c.ReadOp("status")["level"], 2);
    c.Subscribe(1, 1);
    c.Subscribe(1, 2);
    EXPECT_NE(c.ReadOp("status")["message"].get<std::string>().find("in use"), std::string::npos);
  }
  Client after(s.port());
  EXPECT_TRUE(after.ok()) << "the server still serves";
  EXPECT_EQ(after.Greeting().size(), 3u);
}

TEST(FoxgloveWsTest, IdleConnectionsNeverKeepAViewerOut) {
  ServerThread s(Config());
  asio::io_context io;
  std::vector<tcp::socket> idle;
  for (int i = 0; i < 40; ++i) {
    idle.emplace_back(io);
    idle.back().connect({asio::ip::make_address("127.0.0.1"), s.port()});
  }
  Client c(s.port());
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.Greeting().size(), 3u);
  EXPECT_LE(s.Run([&] { return s.server().viewer_count(); }), 33) << "32 handshakes at most";
}

TEST(FoxgloveWsTest, StopClosesEveryViewerWithGoingAway) {
  ServerThread s(Config());
  Client a(s.port());
  Client b(s.port());
  a.Greeting();
  b.Greeting();
  EXPECT_EQ(s.Run([&] { return s.server().viewer_count(); }), 2);
  s.Run([&] { s.server().Stop(); });
  for (Client* c : {&a, &b}) {
    const Client::Message end = c->Read();
    EXPECT_EQ(end.error, websocket::error::closed);
    EXPECT_EQ(c->close_reason().code, websocket::close_code::going_away);
  }
  for (int i = 0; i < 200 && s.Run([&] { return s.server().viewer_count(); }) > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(s.Run([&] { return s.server().viewer_count(); }), 0);
}

// The hub and the view together: the viewer sees what the hub decided, and the decisions are
// those of a hub without a view.
class FakeSink final : public SessionSink {
 public:
  void Send(const wire::ServerMessage& message) override { sent.push_back(message); }
  void Close() override {}
  bool IsLoopback() const override { return true; }
  std::string Describe() const override { return "fake"; }
  std::vector<wire::ServerMessage> sent;
};

struct HubScript {
  std::shared_ptr<FakeSink> a = std::make_shared<FakeSink>(), b = std::make_shared<FakeSink>();
  SessionId sa = 0, sb = 0;

  static wire::ClientMessage Hello(const std::string& name) {
    wire::HelloInfo h;
    h.robot_name = name;
    h.fleet_size = 2;
    h.start_pose = {0.0, 0.0, 0.0};
    h.map_hint = GridGeometry(0.1, {-8.0, -8.0}, {160, 160});
    wire::ClientMessage m;
    *m.mutable_hello() = wire::ToWire(h);
    return m;
  }
  static wire::ClientMessage Observation(int robot, double stamp, Pose2 pose) {
    RobotSpec spec;
    // Nothing in range: open space to explore all round.
    LaserScan scan = Scan(spec.lidar.beams, static_cast<float>(spec.lidar.range_max));
    scan.angle_min = spec.lidar.angle_min;
    scan.angle_increment = spec.lidar.angle_increment();
    scan.range_min = spec.lidar.range_min;
    scan.range_max = spec.lidar.range_max;
    wire::ClientMessage m;
    *m.mutable_observation() =
        wire::ToWire(wire::ObservationInfo{RobotId(robot), stamp, pose, std::move(scan)});
    return m;
  }
  static wire::ClientMessage Request(int robot, double stamp) {
    wire::ClientMessage m;
    *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{RobotId(robot), stamp});
    return m;
  }
  void Join(DecisionHub& hub) {
    sa = hub.Open(a);
    sb = hub.Open(b);
    hub.Receive(sa, Hello("a"));
    hub.Receive(sb, Hello("b"));
  }
  void Round(DecisionHub& hub, double stamp) {
    hub.Receive(sa, Observation(0, stamp, {0.5, 0.0, 0.0}));
    hub.Receive(sb, Observation(1, stamp, {-0.5, 0.0, M_PI / 2}));
    hub.Receive(sa, Request(0, stamp));
    hub.Receive(sb, Request(1, stamp));
  }
};

TEST(FoxgloveWsTest, AViewerOfTheHubSeesItsRobotsPosesGoalsCellsAndMapAndChangesNoDecision) {
  ServerThread s(Config());
  HubConfig hc;
  hc.strategy = "nearest";
  std::unique_ptr<DecisionHub> hub;
  HubScript watched;
  Client c(s.port());
  const auto channels = c.Greeting();
  c.Subscribe(100, channels.at("/map")["id"]);
  c.Subscribe(101, channels.at("/vorex/metrics")["id"]);
  s.Run([&] {
    hub = std::make_unique<DecisionHub>(hc, nullptr, std::nullopt);
    hub->SetLiveView(&s.server());
    watched.Join(*hub);
    return 0;
  });
  std::map<std::string, uint32_t> ids;
  for (int i = 0; i < 2; ++i) {
    const json advertise = c.ReadOp("advertise");
    for (const json& ch : advertise["channels"]) ids[ch["topic"]] = ch["id"];
  }
  const std::map<uint32_t, std::string> topic_of = {
      {1, "/a/pose"}, {2, "/a/goal_pose"}, {3, "/a/cell"}, {4, "/b/goal_pose"}};
  for (const auto& [sub, topic] : topic_of) c.Subscribe(sub, ids.at(topic));
  c.Send({{"op", "ping-for-test"}});
  c.ReadOp("status");
  s.Run([&] {
    watched.Round(*hub, 1.0);
    return 0;
  });
  std::map<uint32_t, std::vector<uint8_t>> got;
  while (got.size() < 6) {
    const std::optional<Client::Data> d = c.ReadData();
    ASSERT_TRUE(d);
    got[d->subscription] = d->payload;
  }
  // What the robots were sent is what the viewer saw.
  const auto goal_of = [](const FakeSink& sink) {
    for (const wire::ServerMessage& m : sink.sent) {
      if (m.has_goal()) return m.goal();
    }
    ADD_FAILURE() << "no goal";
    return wire::Goal();
  };
  const wire::Goal ga = goal_of(*watched.a);
  const wire::Goal gb = goal_of(*watched.b);
  ASSERT_TRUE(ga.has_target() && gb.has_target());
  const ros2::Header at1{ros2::TimeOfNs(1'000'000'000), "map"};
  EXPECT_EQ(got[1], ros2::EncodePoseStamped({at1, ros2::PoseOf({0.5, 0.0, 0.0})}));
  EXPECT_EQ(got[2], ros2::EncodePoseStamped({at1, ros2::PoseOf({ga.target().x(), ga.target().y(),
                                                                ga.target().yaw()})}));
  EXPECT_EQ(got[4], ros2::EncodePoseStamped({at1, ros2::PoseOf({gb.target().x(), gb.target().y(),
                                                                gb.target().yaw()})}));
  std::vector<Point2> cell;
  for (const auto& p : ga.cell()) cell.push_back({p.x(), p.y()});
  EXPECT_EQ(got[3], ros2::EncodePolygonStamped(at1, cell));
  EXPECT_TRUE(cell.empty()) << "nearest decides in no cell: none is sent, none is drawn";
  // The map: the hint's geometry (160 x 160 cells of 0.1 m), some of it known.
  ASSERT_GT(got[100].size(), 160u * 160u);
  EXPECT_EQ(got[101].size(), ros2::EncodeExplorationMetrics(at1, {}).size());

  // The same script on a hub without a view: the same messages to the robots.
  HubScript alone;
  DecisionHub plain(hc, nullptr, std::nullopt);
  alone.Join(plain);
  alone.Round(plain, 1.0);
  s.Run([&] {
    watched.Round(*hub, 2.0);
    hub.reset();
    return 0;
  });
  alone.Round(plain, 2.0);
  for (const auto& [x, y] : {std::pair{watched.a, alone.a}, std::pair{watched.b, alone.b}}) {
    ASSERT_EQ(x->sent.size(), y->sent.size());
    for (size_t i = 0; i < x->sent.size(); ++i) {
      EXPECT_EQ(x->sent[i].SerializeAsString(), y->sent[i].SerializeAsString()) << i;
    }
  }
}

}  // namespace
}  // namespace vorex
