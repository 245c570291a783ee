// spir_station's web server (samples/web/): the Foxglove WebSocket protocol's
// messages as the specification lays them out, what a client may send and
// what is refused, who holds the controls, and the server itself on loopback
// driven by a plain WebSocket client (Boost.Beast's; Foxglove's own client
// library and Chromium drive it in the Web.* tests).
#include "web/controls.h"
#include "web/foxglove_ws.h"
#include "web/server.h"

#include <spir/log/ros2.h>

#include <gtest/gtest.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace {

using namespace spir::web;
using nlohmann::json;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;

TEST(FoxgloveWs, ServerMessagesAreTheSpecificationsJson) {
  const json info = json::parse(serverInfoJson("spir", "42", {"json", "cdr"}));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], json::array({"clientPublish"}));
  EXPECT_EQ(info["supportedEncodings"], json::array({"json", "cdr"}));
  EXPECT_EQ(info["sessionId"], "42");
  const json ad = json::parse(advertiseJson(
      {{7, "/spir/view", "cdr", "foxglove_msgs/msg/CompressedImage", "s", "ros2msg"}}));
  ASSERT_EQ(ad["channels"].size(), 1u);
  EXPECT_EQ(ad["channels"][0]["id"], 7);
  EXPECT_EQ(ad["channels"][0]["schemaEncoding"], "ros2msg");
  // A status carries any text safely: quotes, newlines, bytes that are not UTF-8.
  const json st = json::parse(statusJson(1, "a \"b\"\n\xff<c>"));
  EXPECT_EQ(st["level"], 1);
  EXPECT_NE(st["message"].get<std::string>().find("<c>"), std::string::npos);
}

TEST(FoxgloveWs, MessageDataHeaderIsLittleEndian) {
  const auto h = messageDataHeader(0x04030201u, 0x0c0b0a0908070605ull);
  const std::array<unsigned char, 13> want{1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  EXPECT_EQ(h, want);
}

TEST(FoxgloveWs, ClientOpsParse) {
  const ClientText s =
      parseClientText(R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":1}]})");
  ASSERT_TRUE(std::holds_alternative<Subscribe>(s));
  EXPECT_EQ(std::get<Subscribe>(s).subscriptions.at(0), std::make_pair(3u, 1u));
  const ClientText a = parseClientText(
      R"({"op":"advertise","channels":[{"id":2,"topic":"/cmd_vel","encoding":"json","schemaName":"geometry_msgs/msg/Twist","schema":""}]})");
  ASSERT_TRUE(std::holds_alternative<ClientAdvertise>(a));
  EXPECT_EQ(std::get<ClientAdvertise>(a).channels.at(0).topic, "/cmd_vel");
  const ClientText u = parseClientText(R"({"op":"getParameters","parameterNames":[]})");
  ASSERT_TRUE(std::holds_alternative<UnsupportedOp>(u));
  EXPECT_EQ(std::get<UnsupportedOp>(u).op, "getParameters");
  const std::string binary("\x01\x02\x00\x00\x00{}", 7);
  const ClientData d = parseClientBinary(binary);
  EXPECT_EQ(d.channel, 2u);
  EXPECT_EQ(d.payload, "{}");
}

TEST(FoxgloveWs, MalformedAndOversizedClientMessagesAreRefused) {
  const char* bad[] = {
      "",
      "null",
      "[1]",
      R"({"op":1})",
      R"({"op":"subscribe"})",
      R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
      R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})",
      R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})",
      R"({"op":"subscribe","subscriptions":[7]})",
      R"({"op":"unsubscribe","subscriptionIds":["1"]})",
      R"({"op":"advertise","channels":[{"id":1,"topic":2,"encoding":"json","schemaName":"x"}]})",
      "{\"op\":\"unadvertise\",\"channelIds\":[1],\"x\":\"\xff\"}",  // not UTF-8
  };
  for (const char* text : bad) EXPECT_THROW(parseClientText(text), ProtocolError) << text;
  ProtocolLimits small;
  small.max_entries = 2;
  EXPECT_THROW(parseClientText(R"({"op":"unsubscribe","subscriptionIds":[1,2,3]})", small),
               ProtocolError);
  EXPECT_THROW(parseClientText(std::string(70 * 1024, ' ')), ProtocolError);
  EXPECT_THROW(parseClientText(std::string(20, '[') + std::string(20, ']')), ProtocolError);
  const std::string long_topic = R"({"op":"advertise","channels":[{"id":1,"topic":")" +
                                 std::string(300, 'a') +
                                 R"(","encoding":"json","schemaName":"x"}]})";
  EXPECT_THROW(parseClientText(long_topic), ProtocolError);
  EXPECT_THROW(parseClientBinary(""), ProtocolError);
  EXPECT_THROW(parseClientBinary(std::string("\x02\x00\x00\x00\x00", 5)), ProtocolError);
  EXPECT_THROW(parseClientBinary(std::string("\x01\x00\x00", 3)), ProtocolError);
  EXPECT_THROW(
      parseClientBinary(std::string("\x01\x00\x00\x00\x00", 5) + std::string(65 * 1024, 'x')),
      ProtocolError);
  // A UTF-8 byte-order mark is skipped, and CRLF around JSON is whitespace.
  EXPECT_NO_THROW(parseClientText("\xef\xbb\xbf{\"op\":\"subscribe\",\"subscriptions\":[]}"));
  EXPECT_NO_THROW(parseClientText("\r\n{\"op\":\"unsubscribe\",\"subscriptionIds\":[]}\r\n"));
}

TEST(WebControls, TwistsAsJsonAndCdr) {
  const DriveRequest j =
      driveFromJson(R"({"linear":{"x":0.5},"angular":{"z":-0.25},"key_time_ms":12.5})");
  EXPECT_DOUBLE_EQ(j.linear_x, 0.5);
  EXPECT_DOUBLE_EQ(j.angular_z, -0.25);
  EXPECT_EQ(j.key_time_ms, 12.5);
  EXPECT_DOUBLE_EQ(driveFromJson("{}").linear_x, 0.0);  // absent components are 0, as in ROS
  spir::ros2::Twist t;
  t.linear = {1.25, 0, 0};
  t.angular = {0, 0, 0.5};
  const DriveRequest c = driveFromCdr(spir::ros2::encode(t));
  EXPECT_DOUBLE_EQ(c.linear_x, 1.25);
  EXPECT_DOUBLE_EQ(c.angular_z, 0.5);
  for (const char* bad : {R"({"linear":{"x":1e308}})", R"({"linear":{"x":"1"}})", R"({"linear":3})",
                          R"({"angular":{"z":21}})", R"({"key_time_ms":"now"})", "not json"}) {
    EXPECT_THROW(driveFromJson(bad), ProtocolError) << bad;
  }
  t.linear[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(driveFromCdr(spir::ros2::encode(t)), ProtocolError);
  EXPECT_THROW(driveFromCdr("\x00\x01\x00\x00"), ProtocolError);
}

TEST(WebControls, ViewAndControlRequests) {
  const ViewRequest v = viewFromJson(R"({"condition":"D","ghost":true})");
  EXPECT_EQ(v.condition, "D");
  EXPECT_FALSE(v.prediction.has_value());
  EXPECT_EQ(v.ghost, true);
  EXPECT_THROW(viewFromJson(R"({"condition":"A"})"), ProtocolError);  // the station draws B, C, D
  EXPECT_THROW(viewFromJson(R"({"ghost":1})"), ProtocolError);
  EXPECT_EQ(controlFromJson(R"({"take":true})"), ControlRequest::kTake);
  EXPECT_EQ(controlFromJson(R"({"release":true})"), ControlRequest::kRelease);
  EXPECT_THROW(controlFromJson(R"({"take":true,"release":true})"), ProtocolError);
  EXPECT_THROW(controlFromJson(R"({"take":"yes"})"), ProtocolError);
  EXPECT_THROW(controlFromJson("{}"), ProtocolError);
}

TEST(WebControls, OneClientHoldsTheControls) {
  Controls c;
  EXPECT_TRUE(c.mayDrive(1));  // free: the first drive takes them
  EXPECT_EQ(c.holder(), 1u);
  EXPECT_FALSE(c.mayDrive(2));  // held by 1
  c.take(2);                    // an explicit take-over
  EXPECT_FALSE(c.mayDrive(1));
  EXPECT_TRUE(c.mayDrive(2));
  c.release(1);  // not the holder: nothing
  EXPECT_EQ(c.holder(), 2u);
  c.release(2);
  EXPECT_EQ(c.holder(), 0u);
  EXPECT_EQ(c.changes(), 3u);
}

// A Beast WebSocket client on the server's port.
class Client {
 public:
  Client(std::uint16_t port, const std::string& target, bool subprotocol = true) : ws_(io_) {
    tcp::resolver resolver(io_);
    boost::asio::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)));
    if (subprotocol) {
      ws_.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
        req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1");
      }));
    }
    ws_.handshake("127.0.0.1", target);
  }
  // The next message: text as it is, binary with its opcode byte.
  std::string read(bool* binary = nullptr) {
    beast::flat_buffer b;
    ws_.read(b);
    if (binary) *binary = ws_.got_binary();
    return beast::buffers_to_string(b.data());
  }
  json readJson() { return json::parse(read()); }
  void text(const std::string& s) {
    ws_.text(true);
    ws_.write(boost::asio::buffer(s));
  }
  void binary(const std::string& s) {
    ws_.binary(true);
    ws_.write(boost::asio::buffer(s));
  }

 private:
  boost::asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
};

class WebServer : public testing::Test {
 protected:
  void start(ServerOptions o = {}) {
    o.port = 0;
    server_ = std::make_unique<Server>(
        o,
        std::vector<ServerChannel>{{1, "/a", "json", "a", "{}", "jsonschema"},
                                   {2, "/b", "json", "b", "{}", "jsonschema"}},
        [this](std::uint64_t client, const ClientChannel& channel, std::string_view payload) {
          std::lock_guard lock(mutex_);
          received_.push_back({client, channel.topic, std::string(payload)});
          cv_.notify_all();
        },
        [](std::uint64_t) {});
  }
  struct Received {
    std::uint64_t client;
    std::string topic, payload;
  };
  bool waitFor(std::size_t n) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::seconds(5), [&] { return received_.size() >= n; });
  }
  std::unique_ptr<Server> server_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Received> received_;
};

TEST_F(WebServer, GreetsSubscribesAndSendsTheNewestMessage) {
  start();
  server_->publish(1, 100, std::make_shared<const std::string>("old"));
  server_->publish(1, 200, std::make_shared<const std::string>("new"));
  Client c(server_->port(), "/");
  EXPECT_EQ(c.readJson()["op"], "serverInfo");
  EXPECT_EQ(c.readJson()["op"], "advertise");
  c.text(R"({"op":"subscribe","subscriptions":[{"id":9,"channelId":1}]})");
  bool binary = false;
  const std::string m = c.read(&binary);  // at once: the newest, not the older one
  ASSERT_TRUE(binary);
  ASSERT_EQ(m.size(), 16u);
  EXPECT_EQ(m.substr(0, 5), std::string("\x01\x09\x00\x00\x00", 5));
  EXPECT_EQ(static_cast<unsigned char>(m[5]), 200);
  EXPECT_EQ(m.substr(13), "new");
  EXPECT_TRUE(server_->wanted(1));
  EXPECT_FALSE(server_->wanted(2));
}

TEST_F(WebServer, ClientMessagesReachTheHandlerAndMistakesAreAnswered) {
  start();
  Client c(server_->port(), "/");
  c.read();
  c.read();
  c.text(
      R"({"op":"advertise","channels":[{"id":5,"topic":"/cmd_vel","encoding":"json","schemaName":"geometry_msgs/msg/Twist"}]})");
  c.binary(std::string("\x01\x05\x00\x00\x00", 5) + R"({"linear":{"x":1}})");
  ASSERT_TRUE(waitFor(1));
  EXPECT_EQ(received_[0].topic, "/cmd_vel");
  EXPECT_EQ(received_[0].payload, R"({"linear":{"x":1}})");
  c.binary(std::string("\x01\x06\x00\x00\x00", 5) + "x");  // a channel never advertised
  const json status = c.readJson();
  EXPECT_EQ(status["op"], "status");
  EXPECT_EQ(status["level"], 1);
  EXPECT_NE(status["message"].get<std::string>().find("not advertised"), std::string::npos);
  c.text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":77}]})");
  EXPECT_NE(c.readJson()["message"].get<std::string>().find("no channel 77"), std::string::npos);
  EXPECT_EQ(server_->stats().protocol_errors, 1u);
  EXPECT_EQ(server_->stats().client_messages, 1u);
}

TEST_F(WebServer, TheTokenAndTheSubprotocolAreRequired) {
  ServerOptions o;
  o.token = "s3cret";
  start(o);
  EXPECT_THROW(Client(server_->port(), "/"), beast::system_error);
  EXPECT_THROW(Client(server_->port(), "/?token=s3cre"), beast::system_error);
  EXPECT_THROW(Client(server_->port(), "/?token=s3cret", false), beast::system_error);
  Client ok(server_->port(), "/?token=s3cret");
  EXPECT_EQ(ok.readJson()["op"], "serverInfo");
  EXPECT_EQ(server_->stats().refused, 2u);
}

TEST_F(WebServer, RefusesAnAddressItCannotBind) {
  ServerOptions o;
  o.bind = "not an address";
  EXPECT_THROW(Server(o, {}, nullptr, nullptr), std::runtime_error);
  o.bind = "127.0.0.1";
  o.certificate = "/nonexistent/cert.pem";
  o.key = "/nonexistent/key.pem";
  EXPECT_THROW(Server(o, {}, nullptr, nullptr), std::runtime_error);
}

}  // namespace

namespace {

// A raw HTTP exchange: sends `request`, returns what comes back until the
// server closes the connection or `wait` passes.
std::string httpExchange(std::uint16_t port, const std::string& request,
                         std::chrono::milliseconds wait = std::chrono::milliseconds(3000)) {
  boost::asio::io_context io;
  tcp::socket socket(io);
  socket.connect({boost::asio::ip::make_address("127.0.0.1"), port});
  boost::system::error_code write_error;  // the server may close before all is written
  boost::asio::write(socket, boost::asio::buffer(request), write_error);
  std::string reply;
  const auto until = std::chrono::steady_clock::now() + wait;
  socket.non_blocking(true);
  char chunk[4096];
  while (std::chrono::steady_clock::now() < until) {
    boost::system::error_code ec;
    const std::size_t n = socket.read_some(boost::asio::buffer(chunk), ec);
    if (ec == boost::asio::error::would_block) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (ec) break;  // closed
    reply.append(chunk, n);
    if (reply.find("\r\n\r\n") != std::string::npos &&
        reply.find("Connection: close") != std::string::npos)
      break;
  }
  return reply;
}

TEST_F(WebServer, HostileHttpRequestsCostOnlyThemselves) {
  ServerOptions o;
  o.page_html = "<p>page</p>";
  o.http_timeout = 0.5;
  start(o);
  const std::uint16_t port = server_->port();
  EXPECT_NE(httpExchange(port, "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
                .find("<p>page</p>"),
            std::string::npos);
  // A path is not echoed back (no HTML injection through a 404).
  const std::string missing = httpExchange(port,
                                           "GET /%3Cscript%3Ealert(1)%3C/script%3E<img> "
                                           "HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_NE(missing.find("404"), std::string::npos);
  const std::string body = missing.substr(missing.find("\r\n\r\n"));
  EXPECT_EQ(body.find("script"), std::string::npos);
  EXPECT_EQ(body.find("<img>"), std::string::npos);
  EXPECT_NE(
      httpExchange(port,
                   "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{}")
          .find("405"),
      std::string::npos);
  // Headers over 8 KiB and a body over 4 KiB: the connection is dropped unanswered.
  EXPECT_EQ(httpExchange(port, "GET / HTTP/1.1\r\nHost: x\r\nX-Big: " +
                                   std::string(16 * 1024, 'a') + "\r\n\r\n")
                .find("200"),
            std::string::npos);
  EXPECT_EQ(httpExchange(port, "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 100000\r\n\r\n" +
                                   std::string(100000, 'b'))
                .find("200"),
            std::string::npos);
  // Not HTTP at all, and a connection that sends nothing: closed, the latter
  // after http_timeout.
  EXPECT_EQ(httpExchange(port, std::string("\x16\x03\x01\x00\x05hello", 10)).find("200"),
            std::string::npos);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(httpExchange(port, "", std::chrono::milliseconds(5000)), "");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(4000));
  // After all of that the server still serves.
  EXPECT_NE(
      httpExchange(port, "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").find("200 OK"),
      std::string::npos);
}

}  // namespace
