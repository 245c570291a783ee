#include "web/server.h"

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include <linux/sockios.h>
#include <sys/ioctl.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <variant>

namespace spir::web {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Request = http::request<http::string_body>;

namespace {

// A channel's newest message.
struct Latest {
  std::uint64_t time_ns = 0;
  std::shared_ptr<const std::string> payload;
};

// What the server holds of a connected WebSocket client (server thread only).
class Peer {
 public:
  virtual ~Peer() = default;
  virtual void offer(std::uint32_t channel, const Latest& message) = 0;
  virtual void sendText(std::shared_ptr<const std::string> text) = 0;
};

// The value of `name` in a URL's query ("a=1&token=x"), empty when absent.
std::string queryValue(std::string_view target, std::string_view name) {
  const std::size_t q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t eq = pair.find('=');
    if (eq != std::string_view::npos && pair.substr(0, eq) == name)
      return std::string(pair.substr(eq + 1));
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

// Compares in time that does not depend on where the strings differ.
bool sameSecret(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

// True when a Sec-WebSocket-Protocol list ("a, b") offers the protocol.
bool offersSubprotocol(std::string_view list) {
  while (!list.empty()) {
    const std::size_t comma = list.find(',');
    std::string_view item = list.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item == kSubprotocol) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}

}  // namespace

struct Server::Impl {
  // First, so that it is destroyed last: its handlers own the sessions.
  asio::io_context io{1};
  ServerOptions options;
  std::vector<ServerChannel> channels;
  OnMessage on_message;
  OnClose on_close;
  tcp::acceptor acceptor{io};
  std::optional<asio::ssl::context> tls;
  std::string info_json;
  std::string advertise_json;
  std::thread thread;

  // The server thread's own.
  std::map<std::uint64_t, std::weak_ptr<Peer>> peers;
  std::uint64_t next_client = 1;
  std::map<std::uint32_t, Latest> newest;

  // Any thread's.
  std::vector<std::atomic<int>> subscribers;  // by channel index
  mutable std::mutex mutex;
  ServerStats stats;
  std::vector<std::uint64_t> connected;

  const ServerChannel* channel(std::uint32_t id) const {
    for (const ServerChannel& c : channels) {
      if (c.id == id) return &c;
    }
    return nullptr;
  }
  std::atomic<int>* subscriberCount(std::uint32_t id) {
    for (std::size_t i = 0; i < channels.size(); ++i) {
      if (channels[i].id == id) return &subscribers[i];
    }
    return nullptr;
  }
  template <class F>
  void count(F&& f) {
    std::lock_guard lock(mutex);
    f(stats);
  }
  bool authorised(std::string_view target) const {
    return options.token.empty() || sameSecret(queryValue(target, "token"), options.token);
  }
  std::uint64_t add(const std::shared_ptr<Peer>& peer) {
    const std::uint64_t id = next_client++;
    peers[id] = peer;
    std::lock_guard lock(mutex);
    ++stats.connections;
    connected.push_back(id);
    return id;
  }
  void remove(std::uint64_t id) {
    peers.erase(id);
    {
      std::lock_guard lock(mutex);
      std::erase(connected, id);
    }
    if (on_close) on_close(id);
  }
  std::size_t clientCount() const {
    std::lock_guard lock(mutex);
    return connected.size();
  }
  void accept();
  void start(tcp::socket socket);
};

namespace {

template <class Stream>
constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;

// One WebSocket client: the protocol's ops, the newest message per channel
// waiting, one write in flight.
template <class Stream>
class WsSession : public Peer, public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(Server::Impl& server, Stream&& stream)
      : server_(server), ws_(std::move(stream)), room_timer_(server.io) {}

  void accept(Request request) {
    request_ = std::move(request);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, std::string(kSubprotocol));
      res.set(http::field::server, "spir_station");
    }));
    const ProtocolLimits& l = server_.options.limits;
    ws_.read_message_max(std::max(l.max_text, l.max_payload + 5));
    ws_.async_accept(request_, [self = this->shared_from_this()](beast::error_code ec) {
      if (!ec) self->opened();
    });
  }

  void offer(std::uint32_t channel, const Latest& message) override {
    if (by_channel_.find(channel) == by_channel_.end()) return;
    Latest& slot = waiting_[channel];
    if (slot.payload) server_.count([](ServerStats& s) { ++s.messages_replaced; });
    slot = message;
    pump();
  }

  void sendText(std::shared_ptr<const std::string> text) override {
    if (closed_) return;
    if (texts_.size() >= kMaxTexts) {  // a client that reads nothing: let it go
      beast::get_lowest_layer(ws_).close();
      return;
    }
    texts_.push_back(std::move(text));
    pump();
  }

 private:
  static constexpr std::size_t kMaxTexts = 64;
  static constexpr std::size_t kMaxClientChannels = 64;

  void opened() {
    id_ = server_.add(this->shared_from_this());
    sendText(std::make_shared<const std::string>(server_.info_json));
    sendText(std::make_shared<const std::string>(server_.advertise_json));
    read();
  }

  void read() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      self->onRead(ec);
    });
  }

  void onRead(beast::error_code ec) {
    if (ec) {
      closed();
      return;
    }
    const std::string_view data(static_cast<const char*>(buffer_.data().data()), buffer_.size());
    try {
      if (ws_.got_text()) {
        handleText(data);
      } else {
        handleBinary(data);
      }
    } catch (const ProtocolError& e) {
      server_.count([](ServerStats& s) { ++s.protocol_errors; });
      warn(e.what());
    } catch (const std::exception& e) {  // the station could not act on it
      warn(std::string("spir_station: ") + e.what());
    }
    buffer_.consume(buffer_.size());
    if (!closed_) read();
  }

  void warn(const std::string& message) {
    sendText(std::make_shared<const std::string>(statusJson(1, message)));
  }

  void handleText(std::string_view text) {
    ClientText op = parseClientText(text, server_.options.limits);
    if (auto* s = std::get_if<Subscribe>(&op)) {
      for (const auto& [sub, channel] : s->subscriptions) subscribe(sub, channel);
    } else if (auto* u = std::get_if<Unsubscribe>(&op)) {
      for (std::uint32_t sub : u->subscription_ids) unsubscribe(sub);
    } else if (auto* a = std::get_if<ClientAdvertise>(&op)) {
      for (ClientChannel& c : a->channels) advertise(std::move(c));
    } else if (auto* ua = std::get_if<ClientUnadvertise>(&op)) {
      for (std::uint32_t id : ua->channel_ids) client_channels_.erase(id);
    } else {
      warn("op '" + std::get<UnsupportedOp>(op).op + "' is not supported by this server");
    }
  }

  void subscribe(std::uint32_t sub, std::uint32_t channel) {
    if (server_.channel(channel) == nullptr) {
      warn("subscribe: no channel " + std::to_string(channel));
    } else if (subscriptions_.count(sub) != 0) {
      warn("subscribe: subscription id " + std::to_string(sub) + " is in use");
    } else if (by_channel_.count(channel) != 0) {
      warn("subscribe: already subscribed to channel " + std::to_string(channel));
    } else {
      subscriptions_[sub] = channel;
      by_channel_[channel] = sub;
      ++*server_.subscriberCount(channel);
      const auto newest = server_.newest.find(channel);
      if (newest != server_.newest.end()) offer(channel, newest->second);
    }
  }

  void unsubscribe(std::uint32_t sub) {
    const auto it = subscriptions_.find(sub);
    if (it == subscriptions_.end()) {
      warn("unsubscribe: no subscription " + std::to_string(sub));
      return;
    }
    --*server_.subscriberCount(it->second);
    by_channel_.erase(it->second);
    waiting_.erase(it->second);
    subscriptions_.erase(it);
  }

  void advertise(ClientChannel channel) {
    if (channel.encoding != "json" && channel.encoding != "cdr") {
      warn("advertise: encoding '" + channel.encoding + "' (this server takes json and cdr)");
    } else if (client_channels_.size() >= kMaxClientChannels &&
               client_channels_.count(channel.id) == 0) {
      warn("advertise: more than " + std::to_string(kMaxClientChannels) + " client channels");
    } else {
      client_channels_[channel.id] = std::move(channel);
    }
  }

  void handleBinary(std::string_view bytes) {
    const ClientData data = parseClientBinary(bytes, server_.options.limits);
    const auto it = client_channels_.find(data.channel);
    if (it == client_channels_.end()) {
      throw ProtocolError("message data on channel " + std::to_string(data.channel) +
                          ", which this client has not advertised");
    }
    server_.count([](ServerStats& s) { ++s.client_messages; });
    if (server_.on_message) server_.on_message(id_, it->second, data.payload);
  }

  // Starts the next write: texts first, then the waiting message stamped
  // earliest (so that every channel gets its turn).
  void pump() {
    if (writing_ || closed_ || id_ == 0) return;
    if (!texts_.empty()) {
      writing_ = true;
      ws_.text(true);
      ws_.async_write(asio::buffer(*texts_.front()),
                      [self = this->shared_from_this()](beast::error_code ec, std::size_t n) {
                        self->texts_.pop_front();
                        self->written(ec, n, false);
                      });
      return;
    }
    auto next = waiting_.end();
    for (auto it = waiting_.begin(); it != waiting_.end(); ++it) {
      if (next == waiting_.end() || it->second.time_ns < next->second.time_ns) next = it;
    }
    if (next == waiting_.end()) return;
    const std::size_t backlog = socketBacklog();
    if (backlog > 0 && backlog + next->second.payload->size() > server_.options.send_buffer) {
      waitForRoom();  // the client has not taken what it was sent: hold the newest, look again
      return;
    }
    in_flight_ = std::move(next->second);
    header_ = messageDataHeader(by_channel_.at(next->first), in_flight_.time_ns);
    waiting_.erase(next);
    writing_ = true;
    ws_.binary(true);
    const std::array<asio::const_buffer, 2> buffers{asio::buffer(header_),
                                                    asio::buffer(*in_flight_.payload)};
    ws_.async_write(buffers,
                    [self = this->shared_from_this()](beast::error_code ec, std::size_t n) {
                      self->in_flight_ = {};
                      self->written(ec, n, true);
                    });
  }

  // Bytes the kernel holds for the client, sent but not acknowledged or not
  // yet sent (SIOCOUTQ); 0 where the kernel does not say.
  std::size_t socketBacklog() {
    int queued = 0;
    const int fd = beast::get_lowest_layer(ws_).socket().native_handle();
    if (::ioctl(fd, SIOCOUTQ, &queued) != 0 || queued < 0) return 0;
    return static_cast<std::size_t>(queued);
  }

  void waitForRoom() {
    if (waiting_for_room_) return;
    waiting_for_room_ = true;
    room_timer_.expires_after(std::chrono::milliseconds(10));
    room_timer_.async_wait([self = this->shared_from_this()](beast::error_code) {
      self->waiting_for_room_ = false;
      self->pump();
    });
  }

  void written(beast::error_code ec, std::size_t bytes, bool message) {
    writing_ = false;
    if (ec) {
      closed();
      return;
    }
    server_.count([&](ServerStats& s) {
      s.bytes_sent += bytes;
      if (message) ++s.messages_sent;
    });
    pump();
  }

  void closed() {
    if (closed_) return;
    closed_ = true;
    for (const auto& [sub, channel] : subscriptions_) --*server_.subscriberCount(channel);
    subscriptions_.clear();
    by_channel_.clear();
    waiting_.clear();
    if (id_ != 0) server_.remove(id_);
  }

  Server::Impl& server_;
  websocket::stream<Stream> ws_;
  Request request_;
  beast::flat_buffer buffer_;
  std::uint64_t id_ = 0;
  bool closed_ = false;
  bool writing_ = false;
  std::deque<std::shared_ptr<const std::string>> texts_;
  std::map<std::uint32_t, std::uint32_t> subscriptions_;  // subscription -> channel
  std::map<std::uint32_t, std::uint32_t> by_channel_;     // channel -> subscription
  std::map<std::uint32_t, Latest> waiting_;               // channel -> newest not yet sent
  std::map<std::uint32_t, ClientChannel> client_channels_;
  Latest in_flight_;
  std::array<unsigned char, 13> header_{};
  asio::steady_timer room_timer_;
  bool waiting_for_room_ = false;
};

// One HTTP connection: the page and its script, or an upgrade to WebSocket.
template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(Server::Impl& server, Stream&& stream)
      : server_(server), stream_(std::move(stream)) {}

  void start() {
    beast::get_lowest_layer(stream_).expires_after(timeout());
    if constexpr (kTls<Stream>) {
      stream_.async_handshake(asio::ssl::stream_base::server,
                              [self = this->shared_from_this()](beast::error_code ec) {
                                if (!ec) self->read();
                              });
    } else {
      read();
    }
  }

 private:
  std::chrono::milliseconds timeout() const {
    return std::chrono::milliseconds(static_cast<long>(server_.options.http_timeout * 1000.0));
  }

  void read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(4 * 1024);
    beast::get_lowest_layer(stream_).expires_after(timeout());
    http::async_read(stream_, buffer_, *parser_,
                     [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                       if (!ec) self->handle(self->parser_->release());
                     });
  }

  void handle(Request request) {
    const std::string_view target(request.target().data(), request.target().size());
    if (!server_.authorised(target)) {
      server_.count([](ServerStats& s) { ++s.refused; });
      respond(request, http::status::unauthorized, "text/plain; charset=utf-8",
              "spir_station: this server needs its token (?token=... as it printed at start)\n");
      return;
    }
    if (websocket::is_upgrade(request)) {
      upgrade(std::move(request));
      return;
    }
    if (request.method() != http::verb::get && request.method() != http::verb::head) {
      respond(request, http::status::method_not_allowed, "text/plain; charset=utf-8", "GET only\n");
      return;
    }
    const std::string_view path = target.substr(0, target.find('?'));
    server_.count([](ServerStats& s) { ++s.http_requests; });
    if (path == "/") {
      respond(request, http::status::ok, "text/html; charset=utf-8", server_.options.page_html);
    } else if (path == "/page.js") {
      respond(request, http::status::ok, "text/javascript; charset=utf-8", server_.options.page_js);
    } else {
      respond(request, http::status::not_found, "text/plain; charset=utf-8", "not found\n");
    }
  }

  void upgrade(Request request) {
    const auto offered = request[http::field::sec_websocket_protocol];
    if (!offersSubprotocol(std::string_view(offered.data(), offered.size()))) {
      respond(request, http::status::bad_request, "text/plain; charset=utf-8",
              "this server speaks the subprotocol foxglove.websocket.v1\n");
      return;
    }
    if (server_.clientCount() >= server_.options.max_clients) {
      server_.count([](ServerStats& s) { ++s.refused; });
      respond(request, http::status::service_unavailable, "text/plain; charset=utf-8",
              "too many clients\n");
      return;
    }
    beast::get_lowest_layer(stream_).expires_never();
    std::make_shared<WsSession<Stream>>(server_, std::move(stream_))->accept(std::move(request));
  }

  void respond(const Request& request, http::status status, const char* type,
               const std::string& body) {
    auto res = std::make_shared<http::response<http::string_body>>(status, request.version());
    res->set(http::field::server, "spir_station");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    res->set("Content-Security-Policy",
             "default-src 'none'; script-src 'self'; style-src 'unsafe-inline'; img-src blob:; "
             "connect-src 'self' ws: wss:");
    res->keep_alive(request.keep_alive());
    if (request.method() != http::verb::head) res->body() = body;
    res->prepare_payload();
    if (request.method() == http::verb::head) res->content_length(body.size());
    http::async_write(stream_, *res,
                      [self = this->shared_from_this(), res](beast::error_code ec, std::size_t) {
                        if (!ec && res->keep_alive()) self->read();
                      });
  }

  Server::Impl& server_;
  Stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec) return;  // the acceptor closed
    start(std::move(socket));
    accept();
  });
}

void Server::Impl::start(tcp::socket socket) {
  beast::error_code ignored;
  socket.set_option(asio::socket_base::send_buffer_size(static_cast<int>(options.send_buffer)),
                    ignored);
  socket.set_option(tcp::no_delay(true), ignored);
  if (tls) {
    using Tls = beast::ssl_stream<beast::tcp_stream>;
    std::make_shared<HttpSession<Tls>>(*this, Tls(beast::tcp_stream(std::move(socket)), *tls))
        ->start();
  } else {
    std::make_shared<HttpSession<beast::tcp_stream>>(*this, beast::tcp_stream(std::move(socket)))
        ->start();
  }
}

Server::Server(ServerOptions options, std::vector<ServerChannel> channels, OnMessage on_message,
               OnClose on_close)
    : impl_(std::make_shared<Impl>()) {
  Impl& s = *impl_;
  s.options = std::move(options);
  s.channels = std::move(channels);
  s.on_message = std::move(on_message);
  s.on_close = std::move(on_close);
  s.subscribers = std::vector<std::atomic<int>>(s.channels.size());
  s.info_json = serverInfoJson(
      s.options.name, std::to_string(std::chrono::system_clock::now().time_since_epoch().count()),
      {"json", "cdr"});
  s.advertise_json = advertiseJson(s.channels);
  if (!s.options.certificate.empty() || !s.options.key.empty()) {
    if (s.options.certificate.empty() || s.options.key.empty()) {
      throw std::runtime_error("TLS needs both a certificate and a key");
    }
    s.tls.emplace(asio::ssl::context::tls_server);
    s.tls->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                       asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                       asio::ssl::context::no_tlsv1_1);
    beast::error_code ec;
    s.tls->use_certificate_chain_file(s.options.certificate.string(), ec);
    if (ec)
      throw std::runtime_error("certificate " + s.options.certificate.string() + ": " +
                               ec.message());
    s.tls->use_private_key_file(s.options.key.string(), asio::ssl::context::pem, ec);
    if (ec) throw std::runtime_error("key " + s.options.key.string() + ": " + ec.message());
  }
  beast::error_code ec;
  const auto address = asio::ip::make_address(s.options.bind, ec);
  if (ec) throw std::runtime_error("--serve-bind '" + s.options.bind + "': " + ec.message());
  const tcp::endpoint endpoint(address, s.options.port);
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot serve on " + s.options.bind + ":" +
                             std::to_string(s.options.port) + ": " + ec.message());
  }
  s.accept();
  s.thread = std::thread([&s] { s.io.run(); });
}

Server::~Server() {
  impl_->io.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::uint16_t Server::port() const {
  return impl_->acceptor.local_endpoint().port();
}

std::string Server::url() const {
  const Impl& s = *impl_;
  std::string host = s.options.bind;
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  std::string url =
      std::string(s.tls ? "https://" : "http://") + host + ":" + std::to_string(port()) + "/";
  if (!s.options.token.empty()) url += "?token=" + s.options.token;
  return url;
}

void Server::publish(std::uint32_t channel, std::uint64_t time_ns,
                     std::shared_ptr<const std::string> payload) {
  asio::post(impl_->io, [s = impl_.get(), channel, time_ns, payload = std::move(payload)] {
    const Latest message{time_ns, payload};
    s->newest[channel] = message;
    for (auto& [id, weak] : s->peers) {
      if (auto peer = weak.lock()) peer->offer(channel, message);
    }
  });
}

bool Server::wanted(std::uint32_t channel) const {
  std::atomic<int>* n = impl_->subscriberCount(channel);
  return n != nullptr && n->load() > 0;
}

void Server::status(std::uint64_t client, int level, std::string message) {
  asio::post(impl_->io, [s = impl_.get(), client,
                         text = std::make_shared<const std::string>(statusJson(level, message))] {
    for (auto& [id, weak] : s->peers) {
      if (client != 0 && id != client) continue;
      if (auto peer = weak.lock()) peer->sendText(text);
    }
  });
}

std::vector<std::uint64_t> Server::clients() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->connected;
}

ServerStats Server::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace spir::web
