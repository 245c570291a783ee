#pragma once
// spir_station's web server: the Foxglove WebSocket protocol (foxglove_ws.h)
// and the station's own page over HTTP, on one port, on Boost.Beast.
//
// Built for a poor link. Each client holds, per channel, only the newest
// message not yet sent (a newer one replaces it: latest wins), and one write
// in flight; the kernel's send buffer for the client is bounded
// (ServerOptions::send_buffer): a message is written only when it fits
// beside what the kernel still holds for the client. A slow client gets fewer messages, never
// older ones, and what the server holds stays bounded whatever the client
// does. What clients publish is handed to the station on the server's thread
// as soon as it is read: reading never waits for a write, so commands do not
// queue behind images. A client that subscribes gets the channel's newest
// message at once (a reconnecting client is in step after its first frame).
//
// Who may connect: the server binds ServerOptions::bind; when a token is set,
// both the page and the WebSocket need it in the URL's query (?token=...).
// With a certificate and key, every connection is TLS (https, wss).
//
// Threads: the server runs its own thread. publish(), wanted(), status(),
// clients() and stats() may be called from any thread; the handlers run on
// the server's thread and must not block.
#include "web/foxglove_ws.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace spir::web {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 8765;          ///< 0: a free port (port() says which)
  std::string token;                  ///< required in the URL when not empty
  std::filesystem::path certificate;  ///< PEM; with `key`, TLS
  std::filesystem::path key;          ///< PEM private key
  /// Bytes per client the kernel may hold sent but not yet acknowledged
  /// (or not yet sent), the next message included: a message is written
  /// when it fits with what the kernel holds, or when the kernel holds
  /// nothing; until then the newest message waits, replaced by newer ones.
  /// Also the socket's send buffer size.
  std::size_t send_buffer = 64 * 1024;
  std::size_t max_clients = 16;
  /// s an HTTP connection may take to send a request (or a TLS handshake)
  /// before it is closed.
  double http_timeout = 10.0;
  std::string name = "spir_station";
  /// Served at GET / (text/html) and GET /page.js (text/javascript).
  std::string page_html;
  std::string page_js;
  ProtocolLimits limits;
};

/// Counts since the server started.
struct ServerStats {
  std::uint64_t connections = 0;        ///< WebSocket clients accepted
  std::uint64_t refused = 0;            ///< connections refused: no or a wrong token, too many
  std::uint64_t http_requests = 0;      ///< pages and scripts served
  std::uint64_t messages_sent = 0;      ///< Message Data frames written
  std::uint64_t messages_replaced = 0;  ///< waiting messages a newer one replaced (never sent)
  std::uint64_t bytes_sent = 0;
  std::uint64_t client_messages = 0;  ///< Client Message Data frames handed to the station
  std::uint64_t protocol_errors = 0;  ///< malformed client messages (each answered by a status)
};

class Server {
 public:
  /// A message a client published: the client (an id unique in this server's
  /// life), its channel as it advertised it, and the payload (valid during
  /// the call).
  using OnMessage = std::function<void(std::uint64_t client, const ClientChannel& channel,
                                       std::string_view payload)>;
  /// A client's socket closed.
  using OnClose = std::function<void(std::uint64_t client)>;

  /// Binds and starts the server's thread. Throws std::runtime_error when the
  /// address cannot be bound or the certificate does not load.
  Server(ServerOptions options, std::vector<ServerChannel> channels, OnMessage on_message,
         OnClose on_close);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;
  /// http(s)://bind:port/ with the token, if any.
  std::string url() const;

  /// The channel's newest message, stamped `time_ns` (ns since the epoch),
  /// offered to every client subscribed to it; kept for those who subscribe
  /// later.
  void publish(std::uint32_t channel, std::uint64_t time_ns,
               std::shared_ptr<const std::string> payload);
  /// True when some client is subscribed to the channel (to skip encoding a
  /// view nobody watches).
  bool wanted(std::uint32_t channel) const;
  /// A status message to one client, or to all (client 0).
  void status(std::uint64_t client, int level, std::string message);
  /// The clients connected now.
  std::vector<std::uint64_t> clients() const;
  ServerStats stats() const;

  struct Impl;  // the server's state (server.cpp)

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace spir::web
