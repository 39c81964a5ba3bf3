#include "server/foxglove_ws.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

#include "core/cell_grid.h"
#include "core/coverage.h"
#include "proto/ros2_messages.h"

namespace vorex {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using asio::ip::tcp;
using json = nlohmann::json;

namespace {

using Payload = std::shared_ptr<const std::vector<uint8_t>>;

constexpr uint8_t kMessageDataOpcode = 0x01;
constexpr size_t kMessageDataHeaderBytes = 1 + 4 + 8;
constexpr int kStatusWarning = 1;
constexpr int kStatusError = 2;
// A path keeps a pose when the robot moved this far [m] or turned this much [rad] since the
// last one it kept, and at most this many poses (then every other one is dropped).
constexpr double kPathStepM = 0.05;
constexpr double kPathTurnRad = 0.1;
constexpr size_t kMaxPathPoses = 10000;
// Nesting deeper than this in a client's JSON is refused before parsing.
constexpr int kMaxJsonDepth = 32;
// Connections in their HTTP upgrade at once; one more closes the oldest of them.
constexpr int kMaxHandshakes = 32;

// A robot stamp [s] as whole nanoseconds within builtin_interfaces/Time's range.
uint64_t StampNs(double stamp_s) {
  if (!(stamp_s > 0.0)) return 0;
  constexpr double kMaxS = 2147483647.0;
  if (stamp_s >= kMaxS) return static_cast<uint64_t>(kMaxS) * 1'000'000'000ull;
  return static_cast<uint64_t>(std::llround(stamp_s * 1e9));
}

ros2::Header HeaderAt(double stamp_s, std::string frame) {
  return {ros2::TimeOfNs(StampNs(stamp_s)), std::move(frame)};
}

uint64_t WallNs() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

bool IsLoopback(const asio::ip::address& a) {
  if (a.is_loopback()) return true;
  return a.is_v6() && a.to_v6().is_v4_mapped() &&
         asio::ip::make_address_v4(asio::ip::v4_mapped, a.to_v6()).is_loopback();
}

std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// "%41" -> "A", "+" -> " ", as a URL's query writes them.
std::string PercentDecode(std::string_view s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      const int hi = HexValue(s[i + 1]);
      const int lo = HexValue(s[i + 2]);
      if (hi >= 0 && lo >= 0) {
        out.push_back(static_cast<char>(hi * 16 + lo));
        i += 2;
        continue;
      }
    }
    out.push_back(s[i] == '+' ? ' ' : s[i]);
  }
  return out;
}

// The value of "key" in the query of a request target ("/path?a=1&token=x"), if present.
std::optional<std::string> QueryParameter(std::string_view target, std::string_view key) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view query = target.substr(q + 1);
  const size_t hash = query.find('#');
  if (hash != std::string_view::npos) query = query.substr(0, hash);
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const size_t eq = pair.find('=');
    if (PercentDecode(pair.substr(0, eq)) == key) {
      return eq == std::string_view::npos ? std::string() : PercentDecode(pair.substr(eq + 1));
    }
    if (amp == std::string_view::npos) break;
    query = query.substr(amp + 1);
  }
  return std::nullopt;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

using Request = http::request<http::empty_body>;

// The client lists the Foxglove subprotocol among those it offers.
bool OffersSubprotocol(const Request& request) {
  const auto range = request.equal_range(http::field::sec_websocket_protocol);
  for (auto it = range.first; it != range.second; ++it) {
    std::string_view list(it->value().data(), it->value().size());
    while (!list.empty()) {
      const size_t comma = list.find(',');
      if (Trim(list.substr(0, comma)) == kFoxgloveSubprotocol) return true;
      if (comma == std::string_view::npos) break;
      list = list.substr(comma + 1);
    }
  }
  return false;
}

// The token the request presents: ?token=... in the target, else "Authorization: Bearer ...".
std::optional<std::string> PresentedToken(const Request& request) {
  const std::string_view target(request.target().data(), request.target().size());
  if (auto t = QueryParameter(target, "token")) return t;
  const auto auth = request.find(http::field::authorization);
  if (auth == request.end()) return std::nullopt;
  const std::string_view value = Trim({auth->value().data(), auth->value().size()});
  constexpr std::string_view kBearer = "Bearer ";
  if (value.size() > kBearer.size() && value.substr(0, kBearer.size()) == kBearer) {
    return std::string(Trim(value.substr(kBearer.size())));
  }
  return std::nullopt;
}

// The deepest nesting of arrays and objects in "text" (outside strings), stopping past "limit".
int JsonDepth(std::string_view text, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

// A JSON number that is a whole number in [0, 2^32).
std::optional<uint32_t> UInt32Of(const json& v) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u <= std::numeric_limits<uint32_t>::max()) return static_cast<uint32_t>(u);
  } else if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i >= 0 && i <= std::numeric_limits<uint32_t>::max()) return static_cast<uint32_t>(i);
  }
  return std::nullopt;
}

}  // namespace

struct FoxgloveWsServer::State {
  State(asio::io_context& io_, FoxgloveWsConfig config_, Clock clock_)
      : io(io_), config(std::move(config_)), clock(std::move(clock_)), acceptor(io_) {}

  struct Channel {
    std::string topic;
    std::string_view type;
  };
  // A robot's channels and what a new subscriber is sent at once.
  struct Robot {
    std::string name;
    uint32_t pose = 0, path = 0, goal = 0, cell = 0, cell_grid = 0, scan = 0;
    std::optional<std::pair<double, Pose2>> last_pose;
    std::vector<std::pair<double, Pose2>> path_poses;  // decimated (kPathStepM, kPathTurnRad)
    struct Decision {
      double stamp_s = 0.0;
      std::optional<Pose2> target;
      std::vector<Point2> cell;  // a Euclidean cell's polygon [m]
      // A geodesic cell's map cells (none: not geodesic, or no cell), of "cell_geometry".
      std::vector<CellRun> cell_runs;
      GridGeometry cell_geometry;
    };
    std::optional<Decision> last_decision;
  };

  asio::io_context& io;
  FoxgloveWsConfig config;
  Clock clock;
  tcp::acceptor acceptor;
  bool accepting = true;
  std::string session_id;
  std::map<uint32_t, Channel> channels;
  uint32_t next_channel = 1;
  uint32_t map_channel = 0, metrics_channel = 0, tf_channel = 0;
  std::map<RobotId, Robot> robots;
  std::set<std::shared_ptr<Viewer>> viewers;
  std::map<std::string_view, std::string> schemas;  // ros2msg text by type
  Payload last_map, last_metrics;
  std::optional<std::chrono::steady_clock::time_point> last_map_at;
  bool map_wanted = true;  // a new /map subscriber waits for a fresh map: the next round sends it
  int64_t encoded = 0;
  int64_t dropped = 0;
  uint64_t accepted = 0;  // connections accepted so far
  int64_t dropped_unlogged = 0;
  std::chrono::steady_clock::time_point last_drop_log{};

  json ChannelJson(uint32_t id) {
    const Channel& c = channels.at(id);
    auto [it, fresh] = schemas.try_emplace(c.type);
    if (fresh) it->second = ros2::Ros2MsgDefinition(c.type);
    return {{"id", id},
            {"topic", c.topic},
            {"encoding", "cdr"},
            {"schemaName", std::string(c.type)},
            {"schema", it->second},
            {"schemaEncoding", "ros2msg"}};
  }
  std::string AdvertiseText(const std::vector<uint32_t>& ids) {
    json list = json::array();
    for (uint32_t id : ids) list.push_back(ChannelJson(id));
    return Dump({{"op", "advertise"}, {"channels", list}});
  }
  uint32_t AddChannel(std::string topic, std::string_view type) {
    const uint32_t id = next_channel++;
    channels[id] = {std::move(topic), type};
    return id;
  }
  void Advertise(const std::vector<uint32_t>& ids);
  void Unadvertise(const std::vector<uint32_t>& ids);
  bool Subscribed(uint32_t channel) const;
  void Publish(uint32_t channel, const Payload& payload);
  // What a new subscriber of "channel" gets at once; null when there is nothing to send.
  Payload Latest(uint32_t channel);
  void RemoveRobot(RobotId robot);
  void NoteDropped(int64_t n);

  Payload Encode(std::vector<uint8_t> bytes) {
    ++encoded;
    return std::make_shared<const std::vector<uint8_t>>(std::move(bytes));
  }
  Payload EncodePose(const Robot& r) {
    return Encode(
        ros2::EncodePoseStamped({HeaderAt(r.last_pose->first, std::string(ros2::kMapFrame)),
                                 ros2::PoseOf(r.last_pose->second)}));
  }
  Payload EncodePath(const Robot& r) {
    std::vector<ros2::PoseStamped> poses;
    poses.reserve(r.path_poses.size() + 1);
    for (const auto& [t, p] : r.path_poses) {
      poses.push_back({HeaderAt(t, std::string(ros2::kMapFrame)), ros2::PoseOf(p)});
    }
    const double stamp = r.last_pose ? r.last_pose->first : 0.0;
    if (r.last_pose && (r.path_poses.empty() || r.path_poses.back().first != stamp)) {
      poses.push_back(
          {HeaderAt(stamp, std::string(ros2::kMapFrame)), ros2::PoseOf(r.last_pose->second)});
    }
    return Encode(ros2::EncodePath(HeaderAt(stamp, std::string(ros2::kMapFrame)), poses));
  }
  Payload EncodeGoal(const Robot::Decision& d) {
    return Encode(ros2::EncodePoseStamped(
        {HeaderAt(d.stamp_s, std::string(ros2::kMapFrame)), ros2::PoseOf(*d.target)}));
  }
  Payload EncodeCell(const Robot::Decision& d) {
    return Encode(
        ros2::EncodePolygonStamped(HeaderAt(d.stamp_s, std::string(ros2::kMapFrame)), d.cell));
  }
  // nullptr when the decision's cell holds no map cell.
  Payload EncodeCellGrid(const Robot::Decision& d) {
    const std::optional<OccupancyGrid> grid = CellGridOf(d.cell_runs, d.cell_geometry);
    if (!grid) return nullptr;
    return Encode(
        ros2::EncodeOccupancyGrid(HeaderAt(d.stamp_s, std::string(ros2::kMapFrame)), *grid));
  }
  Payload EncodeMetrics(double stamp_s, int step, const OccupancyGrid& map, double overlap) {
    ros2::ExplorationMetrics m;
    m.step = static_cast<uint32_t>(std::max(0, step));
    m.coverage = KnownShare(map);  // the hub's stored step metric (core/coverage.h)
    m.overlap = overlap;
    return Encode(
        ros2::EncodeExplorationMetrics(HeaderAt(stamp_s, std::string(ros2::kMapFrame)), m));
  }
};

// One viewer's connection: the HTTP upgrade, then the WebSocket session.
class FoxgloveWsServer::Viewer final : public std::enable_shared_from_this<Viewer> {
 public:
  Viewer(std::shared_ptr<State> state, tcp::socket socket)
      : state_(std::move(state)), stream_(std::in_place, std::move(socket)) {
    boost::system::error_code ec;
    const tcp::endpoint peer = stream_->socket().remote_endpoint(ec);
    if (!ec) {
      loopback_ = IsLoopback(peer.address());
      describe_ = "ws " + peer.address().to_string() + ":" + std::to_string(peer.port());
    } else {
      describe_ = "ws (unknown peer)";
    }
  }

  const std::string& describe() const { return describe_; }
  size_t queued_bytes() const { return queued_bytes_; }
  // The handshake is done and the viewer takes messages.
  bool open() const { return open_ && !closing_ && !done_; }
  // Still in its HTTP upgrade (neither open nor gone); "accepted" orders them.
  bool handshaking() const { return !open_ && !done_; }
  uint64_t accepted = 0;

  void Start() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(0);
    stream_->expires_after(Seconds(state_->config.handshake_timeout_s));
    auto self = shared_from_this();
    http::async_read(*stream_, buffer_, *parser_,
                     [self](beast::error_code ec, size_t) { self->OnRequest(ec); });
  }

  std::optional<uint32_t> SubscriptionOf(uint32_t channel) const {
    const auto it = by_channel_.find(channel);
    if (it == by_channel_.end()) return std::nullopt;
    return it->second;
  }

  void SendText(std::string text) {
    if (done_ || (closing_ && !open_)) return;
    Out out;
    out.text = true;
    out.bytes = text.size();
    out.body = std::move(text);
    queued_text_bytes_ += out.bytes;
    queued_bytes_ += out.bytes;
    queue_.push_back(std::move(out));
    if (queued_text_bytes_ > state_->config.max_queued_bytes) {
      spdlog::warn("{}: the viewer does not read ({} bytes of control messages queued); dropped",
                   describe_, queued_text_bytes_);
      Finish();
      return;
    }
    Pump();
  }

  void SendStatus(int level, const std::string& message) {
    SendText(Dump({{"op", "status"}, {"level", level}, {"message", message}}));
  }

  void SendData(uint32_t subscription, const Payload& payload, uint64_t receive_ns) {
    if (!open()) return;
    Out out;
    out.subscription = subscription;
    out.payload = payload;
    out.head[0] = kMessageDataOpcode;
    for (int i = 0; i < 4; ++i) out.head[1 + i] = static_cast<uint8_t>(subscription >> (8 * i));
    for (int i = 0; i < 8; ++i) out.head[5 + i] = static_cast<uint8_t>(receive_ns >> (8 * i));
    out.bytes = kMessageDataHeaderBytes + payload->size();
    // The bounds: first this topic's oldest unsent messages, then the oldest of any topic.
    int same = 0;
    for (const Out& o : queue_) same += (!o.text && o.subscription == subscription) ? 1 : 0;
    int64_t dropped = 0;
    const auto drop_first = [&](auto&& which) {
      const auto it = std::find_if(queue_.begin(), queue_.end(), which);
      if (it == queue_.end()) return false;
      queued_bytes_ -= it->bytes;
      queue_.erase(it);
      ++dropped;
      return true;
    };
    const auto of_this_topic = [subscription](const Out& o) {
      return !o.text && o.subscription == subscription;
    };
    const auto any_data = [](const Out& o) { return !o.text; };
    while (same >= state_->config.max_queued_per_subscription && drop_first(of_this_topic)) --same;
    const size_t bound = state_->config.max_queued_bytes;
    while (queued_bytes_ + out.bytes > bound && drop_first(of_this_topic)) {
    }
    while (queued_bytes_ + out.bytes > bound && drop_first(any_data)) {
    }
    if (dropped > 0) state_->NoteDropped(dropped);
    queued_bytes_ += out.bytes;
    queue_.push_back(std::move(out));
    Pump();
  }

  // The channels are gone: their subscriptions end, their unsent messages are dropped.
  void ChannelsGone(const std::vector<uint32_t>& ids) {
    for (uint32_t channel : ids) {
      const auto it = by_channel_.find(channel);
      if (it == by_channel_.end()) continue;
      DropSubscription(it->second);
    }
  }

  // Sends the queued control messages, then closes with "code".
  void Close(websocket::close_code code, const std::string& reason) {
    if (done_ || closing_) return;
    closing_ = true;
    close_reason_ = websocket::close_reason(code, reason.substr(0, 120));
    std::erase_if(queue_, [this](const Out& o) {
      if (o.text) return false;
      queued_bytes_ -= o.bytes;
      return true;
    });
    if (!open_) {
      Finish();
      return;
    }
    Pump();
  }

  // Closes the socket at once and forgets the viewer.
  void Finish() {
    if (done_) return;
    done_ = true;
    closing_ = true;
    boost::system::error_code ignored;
    if (ws_) {
      beast::get_lowest_layer(*ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
      beast::get_lowest_layer(*ws_).close();
    } else if (stream_) {
      stream_->socket().shutdown(tcp::socket::shutdown_both, ignored);
      stream_->close();
    }
    queue_.clear();
    queued_bytes_ = queued_text_bytes_ = 0;
    if (open_) spdlog::info("{}: viewer disconnected", describe_);
    state_->viewers.erase(shared_from_this());
  }

 private:
  struct Out {
    bool text = false;
    std::string body;           // text
    uint32_t subscription = 0;  // data
    Payload payload;
    std::array<uint8_t, kMessageDataHeaderBytes> head{};
    size_t bytes = 0;
  };

  static std::chrono::steady_clock::duration Seconds(double s) {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(s));
  }

  void OnRequest(beast::error_code ec) {
    if (done_) return;
    if (ec) {
      // Not HTTP, over the header limit, too slow, or gone: nothing to answer.
      spdlog::debug("{}: no WebSocket handshake: {}", describe_, ec.message());
      Finish();
      return;
    }
    const Request& request = parser_->get();
    if (closing_) {
      Refuse(http::status::service_unavailable, "the server is stopping");
      return;
    }
    if (!websocket::is_upgrade(request)) {
      Refuse(http::status::upgrade_required,
             "this is vorexd's live view: connect with a Foxglove WebSocket client (subprotocol " +
                 std::string(kFoxgloveSubprotocol) + ")");
      return;
    }
    if (!OffersSubprotocol(request)) {
      Refuse(http::status::bad_request, "the client must offer the WebSocket subprotocol " +
                                            std::string(kFoxgloveSubprotocol));
      return;
    }
    const std::string& token = state_->config.token;
    if (token.empty()) {
      if (!loopback_) {
        Refuse(http::status::forbidden,
               "this live view has no token and admits only viewers on its own machine");
        return;
      }
    } else {
      const std::optional<std::string> presented = PresentedToken(request);
      if (!presented || !ConstantTimeEquals(*presented, token)) {
        Refuse(http::status::unauthorized,
               presented ? "wrong token" : "a token is required: ws://HOST:PORT/?token=SECRET");
        return;
      }
    }
    int viewers = 0;
    for (const auto& v : state_->viewers) viewers += v->open_ ? 1 : 0;
    if (viewers >= state_->config.max_viewers) {
      Refuse(http::status::service_unavailable,
             "the live view has its maximum of " + std::to_string(viewers) + " viewers");
      return;
    }
    // The WebSocket stream keeps its own timers.
    stream_->expires_never();
    ws_.emplace(std::move(*stream_));
    stream_.reset();
    websocket::stream_base::timeout timeouts{};
    timeouts.handshake_timeout = Seconds(state_->config.handshake_timeout_s);
    timeouts.idle_timeout = Seconds(state_->config.idle_timeout_s);
    timeouts.keep_alive_pings = true;
    ws_->set_option(timeouts);
    ws_->set_option(websocket::stream_base::decorator([](websocket::response_type& response) {
      response.set(http::field::server, "vorexd");
      response.set(http::field::sec_websocket_protocol, std::string(kFoxgloveSubprotocol));
    }));
    ws_->read_message_max(state_->config.max_client_message_bytes);
    ws_->auto_fragment(false);
    auto self = shared_from_this();
    ws_->async_accept(request,
                      [self](beast::error_code accept_ec) { self->OnAccepted(accept_ec); });
  }

  void Refuse(http::status status, const std::string& why) {
    spdlog::info("{}: refused ({} {}): {}", describe_, static_cast<unsigned>(status),
                 std::string(http::obsolete_reason(status)), why);
    refusal_ =
        std::make_shared<http::response<http::string_body>>(status, parser_->get().version());
    refusal_->set(http::field::server, "vorexd");
    refusal_->set(http::field::content_type, "text/plain; charset=utf-8");
    if (status == http::status::upgrade_required) {
      refusal_->set(http::field::upgrade, "websocket");
    }
    refusal_->keep_alive(false);
    refusal_->body() = why + "\n";
    refusal_->prepare_payload();
    stream_->expires_after(Seconds(state_->config.handshake_timeout_s));
    auto self = shared_from_this();
    http::async_write(*stream_, *refusal_, [self](beast::error_code, size_t) { self->Finish(); });
  }

  void OnAccepted(beast::error_code ec) {
    if (done_) return;
    if (ec) {
      spdlog::debug("{}: WebSocket handshake failed: {}", describe_, ec.message());
      Finish();
      return;
    }
    open_ = true;
    spdlog::info("{}: viewer connected", describe_);
    SendText(Dump({{"op", "serverInfo"},
                   {"name", "vorexd"},
                   {"capabilities", json::array()},
                   {"sessionId", state_->session_id}}));
    std::vector<uint32_t> ids;
    for (const auto& [id, c] : state_->channels) ids.push_back(id);
    SendText(state_->AdvertiseText(ids));
    Read();
  }

  void Read() {
    auto self = shared_from_this();
    ws_->async_read(read_buffer_, [self](beast::error_code ec, size_t) { self->OnMessage(ec); });
  }

  void OnMessage(beast::error_code ec) {
    if (done_) return;
    if (ec) {
      // Closed by the viewer, reset, timed out, or a frame Beast refused (it sent the close).
      if (ec != websocket::error::closed) {
        spdlog::debug("{}: {}", describe_, ec.message());
      }
      Finish();
      return;
    }
    const std::string text = beast::buffers_to_string(read_buffer_.data());
    read_buffer_.consume(read_buffer_.size());
    if (closing_) {
      Read();  // until the close handshake completes
      return;
    }
    if (!ws_->got_text()) {
      Fail("binary messages are not accepted: this server offers no client publishing");
      return;
    }
    if (JsonDepth(text, kMaxJsonDepth) > kMaxJsonDepth) {
      Fail("the message nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      return;
    }
    const json message = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (message.is_discarded() || !message.is_object()) {
      Fail("the message is not a JSON object");
      return;
    }
    const auto op = message.find("op");
    if (op == message.end() || !op->is_string()) {
      Fail("the message has no \"op\" string");
      return;
    }
    const std::string name = op->get<std::string>();
    if (name == "subscribe") {
      OnSubscribe(message);
    } else if (name == "unsubscribe") {
      OnUnsubscribe(message);
    } else {
      SendStatus(kStatusWarning, "op \"" + name.substr(0, 64) +
                                     "\" is not supported by this server (it offers no "
                                     "capabilities: subscribe and unsubscribe only)");
    }
    if (!done_ && !closing_) Read();
  }

  void OnSubscribe(const json& message) {
    const auto list = message.find("subscriptions");
    if (list == message.end() || !list->is_array()) {
      SendStatus(kStatusError, "subscribe: \"subscriptions\" must be an array");
      return;
    }
    for (size_t i = 0; i < list->size(); ++i) {
      const json& s = (*list)[i];
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId")) {
        SendStatus(kStatusError, where + ": expected {\"id\": N, \"channelId\": N}");
        continue;
      }
      const std::optional<uint32_t> id = UInt32Of(s["id"]);
      const std::optional<uint32_t> channel = UInt32Of(s["channelId"]);
      if (!id || !channel) {
        SendStatus(kStatusError, where + ": id and channelId must be integers from 0 to 2^32-1");
        continue;
      }
      if (!state_->channels.count(*channel)) {
        SendStatus(kStatusWarning,
                   where + ": channel " + std::to_string(*channel) + " is not advertised");
        continue;
      }
      if (subscriptions_.count(*id)) {
        SendStatus(kStatusError, where + ": subscription id " + std::to_string(*id) + " is in use");
        continue;
      }
      if (by_channel_.count(*channel)) {
        SendStatus(kStatusError, where + ": channel " + std::to_string(*channel) +
                                     " is subscribed already (subscription " +
                                     std::to_string(by_channel_[*channel]) + ")");
        continue;
      }
      subscriptions_[*id] = *channel;
      by_channel_[*channel] = *id;
      if (*channel == state_->map_channel) state_->map_wanted = true;
      if (const Payload latest = state_->Latest(*channel)) SendData(*id, latest, WallNs());
    }
  }

  void OnUnsubscribe(const json& message) {
    const auto list = message.find("subscriptionIds");
    if (list == message.end() || !list->is_array()) {
      SendStatus(kStatusError, "unsubscribe: \"subscriptionIds\" must be an array");
      return;
    }
    for (const json& v : *list) {
      const std::optional<uint32_t> id = UInt32Of(v);
      if (!id || !subscriptions_.count(*id)) {
        SendStatus(kStatusWarning, "unsubscribe: " + Dump(v) + " is not a subscription");
        continue;
      }
      DropSubscription(*id);
    }
  }

  void DropSubscription(uint32_t id) {
    const auto it = subscriptions_.find(id);
    if (it == subscriptions_.end()) return;
    by_channel_.erase(it->second);
    subscriptions_.erase(it);
    std::erase_if(queue_, [this, id](const Out& o) {
      if (o.text || o.subscription != id) return false;
      queued_bytes_ -= o.bytes;
      return true;
    });
  }

  // A client message the server cannot take: says why (status error), then closes (1008).
  void Fail(const std::string& why) {
    spdlog::warn("{}: {}; closing", describe_, why);
    SendStatus(kStatusError, why);
    Close(websocket::close_code::policy_error, why);
  }

  void Pump() {
    if (done_ || !open_ || writing_) return;
    if (queue_.empty()) {
      if (closing_ && !close_started_) {
        close_started_ = true;
        auto self = shared_from_this();
        ws_->async_close(close_reason_, [self](beast::error_code) { self->Finish(); });
      }
      return;
    }
    in_flight_ = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    auto self = shared_from_this();
    const auto done = [self](beast::error_code ec, size_t) { self->OnWritten(ec); };
    if (in_flight_->text) {
      ws_->text(true);
      ws_->async_write(asio::buffer(in_flight_->body), done);
    } else {
      ws_->binary(true);
      const std::array<asio::const_buffer, 2> buffers = {asio::buffer(in_flight_->head),
                                                         asio::buffer(*in_flight_->payload)};
      ws_->async_write(buffers, done);
    }
  }

  void OnWritten(beast::error_code ec) {
    writing_ = false;
    if (done_) return;
    if (ec) {
      Finish();
      return;
    }
    queued_bytes_ -= in_flight_->bytes;
    if (in_flight_->text) queued_text_bytes_ -= in_flight_->bytes;
    in_flight_.reset();
    Pump();
  }

  std::shared_ptr<State> state_;
  std::optional<beast::tcp_stream> stream_;  // until the upgrade
  std::optional<websocket::stream<beast::tcp_stream>> ws_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  std::shared_ptr<http::response<http::string_body>> refusal_;
  beast::flat_buffer read_buffer_;
  std::deque<Out> queue_;
  std::optional<Out> in_flight_;
  size_t queued_bytes_ = 0;                     // queue_ and in_flight_
  size_t queued_text_bytes_ = 0;                // ... of which control messages
  std::map<uint32_t, uint32_t> subscriptions_;  // subscription id -> channel
  std::map<uint32_t, uint32_t> by_channel_;     // channel -> subscription id
  bool open_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool close_started_ = false;
  bool done_ = false;
  bool loopback_ = false;
  websocket::close_reason close_reason_;
  std::string describe_;
};

void FoxgloveWsServer::State::Advertise(const std::vector<uint32_t>& ids) {
  if (ids.empty()) return;
  std::string text;
  for (const auto& v : std::vector<std::shared_ptr<Viewer>>(viewers.begin(), viewers.end())) {
    if (!v->open()) continue;
    if (text.empty()) text = AdvertiseText(ids);
    v->SendText(text);
  }
}

void FoxgloveWsServer::State::Unadvertise(const std::vector<uint32_t>& ids) {
  if (ids.empty()) return;
  const std::string text = Dump({{"op", "unadvertise"}, {"channelIds", ids}});
  for (const auto& v : std::vector<std::shared_ptr<Viewer>>(viewers.begin(), viewers.end())) {
    v->ChannelsGone(ids);
    if (v->open()) v->SendText(text);
  }
  for (uint32_t id : ids) channels.erase(id);
}

bool FoxgloveWsServer::State::Subscribed(uint32_t channel) const {
  return std::any_of(viewers.begin(), viewers.end(), [channel](const auto& v) {
    return v->open() && v->SubscriptionOf(channel).has_value();
  });
}

void FoxgloveWsServer::State::Publish(uint32_t channel, const Payload& payload) {
  const uint64_t now = WallNs();
  for (const auto& v : std::vector<std::shared_ptr<Viewer>>(viewers.begin(), viewers.end())) {
    if (!v->open()) continue;
    if (const std::optional<uint32_t> sub = v->SubscriptionOf(channel)) {
      v->SendData(*sub, payload, now);
    }
  }
}

Payload FoxgloveWsServer::State::Latest(uint32_t channel) {
  if (channel == map_channel) return last_map;
  if (channel == metrics_channel) return last_metrics;
  for (auto& [id, r] : robots) {
    if (channel == r.pose) return r.last_pose ? EncodePose(r) : nullptr;
    if (channel == r.path) return r.last_pose ? EncodePath(r) : nullptr;
    if (channel == r.goal) {
      return r.last_decision && r.last_decision->target ? EncodeGoal(*r.last_decision) : nullptr;
    }
    if (channel == r.cell) return r.last_decision ? EncodeCell(*r.last_decision) : nullptr;
    if (channel == r.cell_grid) {
      return r.last_decision ? EncodeCellGrid(*r.last_decision) : nullptr;
    }
  }
  return nullptr;  // scans and /tf only as they come
}

void FoxgloveWsServer::State::RemoveRobot(RobotId robot) {
  const auto it = robots.find(robot);
  if (it == robots.end()) return;
  const Robot& r = it->second;
  const std::vector<uint32_t> ids = {r.pose, r.path, r.goal, r.cell, r.cell_grid, r.scan};
  robots.erase(it);
  Unadvertise(ids);
}

void FoxgloveWsServer::State::NoteDropped(int64_t n) {
  dropped += n;
  dropped_unlogged += n;
  const auto now = std::chrono::steady_clock::now();
  if (last_drop_log == std::chrono::steady_clock::time_point{} ||
      now - last_drop_log >= std::chrono::seconds(10)) {
    spdlog::warn("ws: {} message(s) dropped for viewers that read slower than the fleet runs",
                 dropped_unlogged);
    last_drop_log = now;
    dropped_unlogged = 0;
  }
}

namespace {

void Accept(const std::shared_ptr<FoxgloveWsServer::State>& state) {
  state->acceptor.async_accept([state](boost::system::error_code ec, tcp::socket socket) {
    if (!state->accepting) return;
    if (ec) {
      if (ec == asio::error::operation_aborted) return;
      spdlog::warn("ws accept: {}", ec.message());
      // Out of descriptors or memory: wait a little rather than spin.
      auto timer = std::make_shared<asio::steady_timer>(state->io, std::chrono::milliseconds(200));
      timer->async_wait([state, timer](boost::system::error_code wait_ec) {
        if (!wait_ec && state->accepting) Accept(state);
      });
      return;
    }
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    auto viewer = std::make_shared<FoxgloveWsServer::Viewer>(state, std::move(socket));
    viewer->accepted = ++state->accepted;
    // Room for the newcomer at the expense of the connection longest in its handshake: idle
    // connections never keep a viewer out, nor take the daemon's descriptors.
    std::shared_ptr<FoxgloveWsServer::Viewer> oldest;
    int handshaking = 0;
    for (const auto& v : state->viewers) {
      if (!v->handshaking()) continue;
      ++handshaking;
      if (!oldest || v->accepted < oldest->accepted) oldest = v;
    }
    if (handshaking >= kMaxHandshakes && oldest) {
      spdlog::debug("{}: closed: {} connections in their handshake", oldest->describe(),
                    handshaking);
      oldest->Finish();
    }
    state->viewers.insert(viewer);
    viewer->Start();
    Accept(state);
  });
}

}  // namespace

void FoxgloveWsServer::Check(const FoxgloveWsConfig& c) {
  const std::string where = c.host + ":" + std::to_string(c.port);
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(c.host, ec);
  if (ec) throw FoxgloveWsConfigError("ws listen: \"" + c.host + "\" is not an IP address");
  if (!IsLoopback(address) && c.token.empty()) {
    throw FoxgloveWsConfigError(
        "ws listen " + where +
        ": not a loopback address, and the live view has no token: set one (--ws-token, "
        "ws.token) to serve viewers on the network, or listen on 127.0.0.1");
  }
  if (c.max_viewers < 1) throw FoxgloveWsConfigError("ws.max_viewers: must be >= 1");
  if (c.max_queued_per_subscription < 1) {
    throw FoxgloveWsConfigError("ws.max_queued_per_subscription: must be >= 1");
  }
  if (c.max_queued_bytes < 64 * 1024) {
    throw FoxgloveWsConfigError("ws.max_queued_bytes: must be >= 65536");
  }
  if (!(c.map_interval_s >= 0.0) || !std::isfinite(c.map_interval_s)) {
    throw FoxgloveWsConfigError("ws.map_interval_s: must be >= 0");
  }
  if (!(c.handshake_timeout_s > 0.0) || !(c.idle_timeout_s > 0.0)) {
    throw FoxgloveWsConfigError("ws timeouts: must be > 0");
  }
  if (c.max_client_message_bytes < 1024) {
    throw FoxgloveWsConfigError("ws.max_client_message_bytes: must be >= 1024");
  }
}

FoxgloveWsServer::FoxgloveWsServer(asio::io_context& io, FoxgloveWsConfig config, Clock clock)
    : state_(std::make_shared<State>(io, std::move(config), std::move(clock))) {
  State& s = *state_;
  if (!s.clock) s.clock = [] { return std::chrono::steady_clock::now(); };
  const FoxgloveWsConfig& c = s.config;
  Check(c);
  const std::string where = c.host + ":" + std::to_string(c.port);
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(c.host, ec);
  s.session_id = std::to_string(WallNs() / 1'000'000);
  s.map_channel = s.AddChannel(std::string(ros2::kMapTopic), ros2::kOccupancyGridType);
  s.metrics_channel = s.AddChannel(std::string(ros2::kMetricsTopic), ros2::kExplorationMetricsType);
  s.tf_channel = s.AddChannel(std::string(ros2::kTfTopic), ros2::kTfMessageType);

  const tcp::endpoint endpoint(address, c.port);
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("ws: cannot listen on " + where + ": " + ec.message());
  Accept(state_);
}

FoxgloveWsServer::~FoxgloveWsServer() {
  state_->accepting = false;
  boost::system::error_code ignored;
  state_->acceptor.close(ignored);
  for (const auto& v :
       std::vector<std::shared_ptr<Viewer>>(state_->viewers.begin(), state_->viewers.end())) {
    v->Finish();
  }
}

tcp::endpoint FoxgloveWsServer::endpoint() const { return state_->acceptor.local_endpoint(); }

void FoxgloveWsServer::Stop() {
  state_->accepting = false;
  boost::system::error_code ignored;
  state_->acceptor.close(ignored);
  for (const auto& v :
       std::vector<std::shared_ptr<Viewer>>(state_->viewers.begin(), state_->viewers.end())) {
    v->Close(websocket::close_code::going_away, "the server is stopping");
  }
}

int FoxgloveWsServer::viewer_count() const { return static_cast<int>(state_->viewers.size()); }
int FoxgloveWsServer::channel_count() const { return static_cast<int>(state_->channels.size()); }
int64_t FoxgloveWsServer::encoded_messages() const { return state_->encoded; }
int64_t FoxgloveWsServer::dropped_messages() const { return state_->dropped; }
size_t FoxgloveWsServer::queued_bytes() const {
  size_t total = 0;
  for (const auto& v : state_->viewers) total += v->queued_bytes();
  return total;
}

void FoxgloveWsServer::OnRobotJoined(RobotId robot, const std::string& name) {
  State& s = *state_;
  s.RemoveRobot(robot);
  for (const auto& [id, r] : s.robots) {
    if (r.name == name) {
      s.RemoveRobot(id);  // a robot of that name that never left: its topics are taken over
      break;
    }
  }
  State::Robot r;
  r.name = name;
  r.pose = s.AddChannel(ros2::PoseTopic(name), ros2::kPoseStampedType);
  r.path = s.AddChannel(ros2::PathTopic(name), ros2::kPathType);
  r.goal = s.AddChannel(ros2::GoalPoseTopic(name), ros2::kPoseStampedType);
  r.cell = s.AddChannel(ros2::CellTopic(name), ros2::kPolygonStampedType);
  r.cell_grid = s.AddChannel(ros2::CellGridTopic(name), ros2::kOccupancyGridType);
  r.scan = s.AddChannel(ros2::ScanTopic(name), ros2::kLaserScanType);
  const std::vector<uint32_t> ids = {r.pose, r.path, r.goal, r.cell, r.cell_grid, r.scan};
  s.robots[robot] = std::move(r);
  s.Advertise(ids);
}

void FoxgloveWsServer::OnRobotLeft(RobotId robot) { state_->RemoveRobot(robot); }

void FoxgloveWsServer::OnPose(RobotId robot, double stamp_s, const Pose2& pose,
                              const LaserScan& scan) {
  State& s = *state_;
  const auto it = s.robots.find(robot);
  if (it == s.robots.end()) return;
  State::Robot& r = it->second;
  r.last_pose = {stamp_s, pose};
  // The path: kept decimated and bounded whether or not anyone watches (a late viewer sees
  // the whole trajectory); a push_back at most per observation.
  const bool keep =
      r.path_poses.empty() ||
      Distance(r.path_poses.back().second.position(), pose.position()) >= kPathStepM ||
      std::abs(std::remainder(pose.yaw - r.path_poses.back().second.yaw, 2.0 * M_PI)) >=
          kPathTurnRad;
  if (keep) {
    if (r.path_poses.size() >= kMaxPathPoses) {
      size_t k = 0;
      for (size_t i = 0; i < r.path_poses.size(); i += 2) r.path_poses[k++] = r.path_poses[i];
      r.path_poses.resize(k);
    }
    r.path_poses.emplace_back(stamp_s, pose);
  }
  if (s.Subscribed(r.pose)) s.Publish(r.pose, s.EncodePose(r));
  if (s.Subscribed(r.scan)) {
    s.Publish(r.scan, s.Encode(ros2::EncodeLaserScan(HeaderAt(stamp_s, ros2::BaseLinkFrame(r.name)),
                                                     scan)));
  }
  if (s.Subscribed(s.tf_channel)) {
    ros2::TransformStamped t;
    t.header = HeaderAt(stamp_s, std::string(ros2::kMapFrame));
    t.child_frame_id = ros2::BaseLinkFrame(r.name);
    t.x = pose.x;
    t.y = pose.y;
    t.rotation = ros2::YawToQuaternion(pose.yaw);
    s.Publish(s.tf_channel, s.Encode(ros2::EncodeTfMessage(std::span(&t, 1))));
  }
}

void FoxgloveWsServer::OnDecision(RobotId robot, double stamp_s, const std::optional<Pose2>& target,
                                  const DecisionCell& cell, const GridGeometry& cell_geometry) {
  State& s = *state_;
  const auto it = s.robots.find(robot);
  if (it == s.robots.end()) return;
  State::Robot& r = it->second;
  State::Robot::Decision d;
  d.stamp_s = stamp_s;
  d.target = target;
  if (cell.kind == CellKind::kEuclidean) d.cell = cell.polygon;
  if (cell.kind == CellKind::kGeodesic) {
    d.cell_runs = cell.runs;
    d.cell_geometry = cell_geometry;
  }
  r.last_decision = std::move(d);
  if (target && s.Subscribed(r.goal)) s.Publish(r.goal, s.EncodeGoal(*r.last_decision));
  if (s.Subscribed(r.cell)) s.Publish(r.cell, s.EncodeCell(*r.last_decision));
  if (!r.last_decision->cell_runs.empty() && s.Subscribed(r.cell_grid)) {
    if (Payload grid = s.EncodeCellGrid(*r.last_decision)) s.Publish(r.cell_grid, grid);
  }
  if (r.last_pose && s.Subscribed(r.path)) s.Publish(r.path, s.EncodePath(r));
}

void FoxgloveWsServer::OnRound(double stamp_s, int step, const MapSource& map) {
  State& s = *state_;
  if (s.Subscribed(s.metrics_channel)) {
    s.last_metrics =
        s.EncodeMetrics(stamp_s, step, map(), std::numeric_limits<double>::quiet_NaN());
    s.Publish(s.metrics_channel, s.last_metrics);
  }
  if (!s.Subscribed(s.map_channel)) return;
  const auto now = s.clock();
  const bool due =
      s.map_wanted || !s.last_map_at ||
      std::chrono::duration<double>(now - *s.last_map_at).count() >= s.config.map_interval_s;
  if (!due) return;
  s.last_map =
      s.Encode(ros2::EncodeOccupancyGrid(HeaderAt(stamp_s, std::string(ros2::kMapFrame)), map()));
  s.last_map_at = now;
  s.map_wanted = false;
  s.Publish(s.map_channel, s.last_map);
}

void FoxgloveWsServer::OnEpisodeEnded(double stamp_s, int step, const MapSource& map,
                                      std::optional<double> overlap) {
  State& s = *state_;
  if (s.Subscribed(s.metrics_channel)) {
    s.last_metrics = s.EncodeMetrics(stamp_s, step, map(),
                                     overlap.value_or(std::numeric_limits<double>::quiet_NaN()));
    s.Publish(s.metrics_channel, s.last_metrics);
  }
  if (s.Subscribed(s.map_channel)) {
    s.last_map =
        s.Encode(ros2::EncodeOccupancyGrid(HeaderAt(stamp_s, std::string(ros2::kMapFrame)), map()));
    s.last_map_at = s.clock();
    s.Publish(s.map_channel, s.last_map);
  }
  std::vector<RobotId> left;
  for (const auto& [id, r] : s.robots) left.push_back(id);
  for (RobotId id : left) s.RemoveRobot(id);
}

}  // namespace vorex
