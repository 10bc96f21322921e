// HTTPS webhooks (libevent's OpenSSL bufferevents) against a TLS receiver in the test, with a
// self-signed certificate for IP 127.0.0.1 made here with OpenSSL: verified when the certificate
// is given as ca_file, refused (and retried) when it is not, delivered unverified on request.
#include "actiond/core/clock.hpp"
#include "actiond/service/webhook_signature.hpp"
#include "server_fixture.hpp"

#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>

#include <cstdio>

using namespace actiond;
using namespace actiond::service;
using actiond::test::eventually;

namespace {


// A self-signed certificate (its own CA) for IP:127.0.0.1, and its key.
struct SelfSigned {
  EVP_PKEY* key = nullptr;
  X509* cert = nullptr;
  SelfSigned() {
    key = EVP_EC_gen("P-256");
    cert = X509_new();
    X509_set_version(cert, 2);
    ASN1_INTEGER_set(X509_get_serialNumber(cert), 1);
    X509_gmtime_adj(X509_getm_notBefore(cert), -60);
    X509_gmtime_adj(X509_getm_notAfter(cert), 3600);
    X509_set_pubkey(cert, key);
    X509_NAME* name = X509_get_subject_name(cert);
    X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                               reinterpret_cast<const unsigned char*>("actiond test"), -1, -1, 0);
    X509_set_issuer_name(cert, name);
    X509V3_CTX ctx;
    X509V3_set_ctx_nodb(&ctx);
    X509V3_set_ctx(&ctx, cert, cert, nullptr, nullptr, 0);
    for (auto [nid, value] : {std::pair{NID_subject_alt_name, "IP:127.0.0.1"},
                              std::pair{NID_basic_constraints, "critical,CA:TRUE"}}) {
      X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
      X509_add_ext(cert, ext, -1);
      X509_EXTENSION_free(ext);
    }
    X509_sign(cert, key, EVP_sha256());
  }
  ~SelfSigned() {
    X509_free(cert);
    EVP_PKEY_free(key);
  }
  void write_pem(const std::string& path) const {
    FILE* f = std::fopen(path.c_str(), "w");
    PEM_write_X509(f, cert);
    std::fclose(f);
  }
};

// A TLS receiver on 127.0.0.1: one connection at a time, answers 200, records the requests.
class TlsReceiver {
 public:
  explicit TlsReceiver(const SelfSigned& id) {
    ctx_ = SSL_CTX_new(TLS_server_method());
    SSL_CTX_use_certificate(ctx_, id.cert);
    SSL_CTX_use_PrivateKey(ctx_, id.key);
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::listen(fd_, 16);
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~TlsReceiver() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
    SSL_CTX_free(ctx_);
  }
  int port() const { return port_; }
  int handshakes_failed() const { return failed_; }
  std::vector<test::HttpReply> requests() const {
    std::lock_guard l(mu_);
    return requests_;
  }
  size_t count() const {
    std::lock_guard l(mu_);
    return requests_.size();
  }

 private:
  void run() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      int c = ::accept(fd_, nullptr, nullptr);
      if (c < 0) continue;
      timeval tv{3, 0};
      setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
      SSL* ssl = SSL_new(ctx_);
      SSL_set_fd(ssl, c);
      if (SSL_accept(ssl) == 1) {
        std::string data;
        char buf[8192];
        size_t need = std::string::npos;
        for (int n; (n = SSL_read(ssl, buf, sizeof buf)) > 0;) {
          data.append(buf, size_t(n));
          size_t he = data.find("\r\n\r\n");
          if (he != std::string::npos && need == std::string::npos) {
            auto h = test::parse_reply("HTTP/1.1 000 X\r\n" + data.substr(data.find("\r\n") + 2));
            need = he + 4 + size_t(std::atoi(h.headers["content-length"].c_str()));
          }
          if (data.size() >= need) break;
        }
        auto r = test::parse_reply("HTTP/1.1 000 X\r\n" + data.substr(data.find("\r\n") + 2));
        {
          std::lock_guard l(mu_);
          requests_.push_back(r);
        }
        const std::string answer = "HTTP/1.1 200 OK\r\nContent-Length: 2\r\nConnection: close\r\n\r\nok";
        SSL_write(ssl, answer.data(), int(answer.size()));
        SSL_shutdown(ssl);
      } else {
        ++failed_;
        ERR_clear_error();
      }
      SSL_free(ssl);
      ::close(c);
    }
  }
  SSL_CTX* ctx_ = nullptr;
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> failed_{0};
  std::thread thread_;
  mutable std::mutex mu_;
  std::vector<test::HttpReply> requests_;
};

WebhookParams https_hook(int port, const std::string& name) {
  WebhookParams w;
  w.name = name;
  w.url = "https://127.0.0.1:" + std::to_string(port) + "/hooks";
  w.secret = test::kWebhookSecret;
  return w;
}

}  // namespace

TEST_CASE("https webhooks: verified against ca_file, refused without it, unverified on request") {
  SelfSigned id;
  auto dir = test::scratch_dir("wh_https_cert");
  const std::string ca = (dir / "receiver.pem").string();
  id.write_pem(ca);
  TlsReceiver trusted(id), untrusted(id), unchecked(id);
  auto p = test::loopback_params("wh_https");
  auto good = https_hook(trusted.port(), "trusted");
  good.ca_file = ca;
  auto unknown = https_hook(untrusted.port(), "untrusted");  // the system CAs do not know it
  auto off = https_hook(unchecked.port(), "unchecked");
  off.verify_tls = false;
  p.webhooks = {good, unknown, off};
  p.webhook_max_attempts = 2;
  Server server(p);
  server.start();
  const uint64_t id1 =
      server.publish(test::sample_event(EventType::action_started, 4, "waving", 0.9, wall_seconds()));
  REQUIRE(eventually([&] { return trusted.count() == 1 && unchecked.count() == 1; }, 10000));
  for (auto* rx : {&trusted, &unchecked}) {
    auto r = rx->requests().at(0);
    CHECK(r.headers["webhook-id"] == "evt_" + std::to_string(id1));
    CHECK(verify_webhook(test::kWebhookSecret, r.headers["webhook-id"], r.headers["webhook-timestamp"], r.body,
                         r.headers["webhook-signature"], int64_t(wall_seconds())));
  }
  // The unknown certificate fails verification on every attempt, and then for good.
  REQUIRE(eventually([&] { return server.counters().webhook_failures == 1; }, 10000));
  CHECK(untrusted.count() == 0);
  // The receiver counts a failed handshake on its own thread, after the client gave up on it.
  CHECK(eventually([&] { return untrusted.handshakes_failed() == 2; }, 3000));
  CHECK(server.counters().webhook_deliveries == 2);
  CHECK(server.counters().webhook_attempt_failures == 2);
}
