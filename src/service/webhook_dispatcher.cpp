#include "actiond/service/webhook_dispatcher.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/service/event_json.hpp"
#include "actiond/service/webhook_signature.hpp"
#include "actiond/version.hpp"

#include <event2/buffer.h>
#include <event2/bufferevent.h>
#include <event2/bufferevent_ssl.h>
#include <event2/dns.h>
#include <event2/event.h>
#include <event2/http.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>

#include <arpa/inet.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <random>

namespace actiond::service {

WebhookUrl parse_webhook_url(const std::string& url) {
  evhttp_uri* u = evhttp_uri_parse(url.c_str());
  if (!u)
    throw InputError("webhook url '" + url + "': not a valid URL (expected http[s]://host[:port]/path)");
  WebhookUrl out;
  const char* scheme = evhttp_uri_get_scheme(u);
  const char* host = evhttp_uri_get_host(u);
  std::string s = scheme ? scheme : "";
  std::string h = host ? host : "";
  int port = evhttp_uri_get_port(u);
  std::string path = evhttp_uri_get_path(u) ? evhttp_uri_get_path(u) : "";
  const std::string query = evhttp_uri_get_query(u) ? evhttp_uri_get_query(u) : "";
  evhttp_uri_free(u);
  if (s != "http" && s != "https")
    throw InputError("webhook url '" + url + "': the scheme must be http or https");
  if (h.empty()) throw InputError("webhook url '" + url + "': no host");
  if (h.front() == '[' && h.back() == ']') h = h.substr(1, h.size() - 2);
  out.https = s == "https";
  out.host = h;
  out.port = port > 0 ? port : (out.https ? 443 : 80);
  out.target = path.empty() ? "/" : path;
  if (!query.empty()) out.target += "?" + query;
  return out;
}

bool webhook_accepts(const WebhookParams& w, const Event& e) {
  if (!w.events.empty() && std::find(w.events.begin(), w.events.end(), to_string(e.type)) == w.events.end())
    return false;
  if (!w.actions.empty() && std::find(w.actions.begin(), w.actions.end(), e.action) == w.actions.end())
    return false;
  if (e.confidence < w.min_confidence) return false;
  if (w.min_duration_s > 0) {
    auto d = e.duration();
    if (!d || *d < w.min_duration_s) return false;
  }
  return true;
}

static std::string iso8601(double t) {
  std::time_t secs = std::time_t(std::floor(t));
  int ms = std::clamp(int(std::lround((t - double(secs)) * 1000.0)), 0, 999);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, ms);
  return out;
}

std::string webhook_body(const Event& e, const std::string& name) {
  nlohmann::json j = {{"type", to_string(e.type)}, {"timestamp", iso8601(e.time())}, {"data", to_json(e, name)}};
  return j.dump();
}

struct WebhookDispatcher::Endpoint {
  WebhookDispatcher* owner = nullptr;
  WebhookParams params;
  WebhookUrl url;
  SSL_CTX* ssl = nullptr;
  std::deque<WebhookDelivery> queue;
  evhttp_connection* conn = nullptr;  // the attempt in flight
  bufferevent* bev = nullptr;         // its TLS bufferevent (for error messages)
  bool failing = false;               // the last attempt failed (log state changes only)
  bool disabled = false;              // answered 410 Gone: no more attempts this run
  int last_status = 0;
  std::string last_error;
  ~Endpoint() {
    if (ssl) SSL_CTX_free(ssl);
  }
};

static std::string ssl_errors() {
  std::string s;
  while (unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    s += (s.empty() ? "" : "; ") + std::string(buf);
  }
  return s;
}

static bool is_ip_literal(const std::string& h) {
  unsigned char buf[16];
  return inet_pton(AF_INET, h.c_str(), buf) == 1 || inet_pton(AF_INET6, h.c_str(), buf) == 1;
}

WebhookDispatcher::WebhookDispatcher(event_base* base, const ServiceParams& params, EventStore& store,
                                     WebhookCounters& counters)
    : base_(base), params_(params), store_(store), counters_(counters) {
  bool need_dns = false;
  check(params);
  for (const auto& w : params.webhooks) {
    auto ep = std::make_unique<Endpoint>();
    ep->owner = this;
    ep->params = w;
    ep->url = parse_webhook_url(w.url);
    const std::string name = w.queue_name();
    if (ep->url.https) {
      ep->ssl = SSL_CTX_new(TLS_client_method());
      if (!ep->ssl) throw InputError("webhook '" + name + "': cannot create a TLS context: " + ssl_errors());
      SSL_CTX_set_min_proto_version(ep->ssl, TLS1_2_VERSION);
      SSL_CTX_set_default_verify_paths(ep->ssl);
      if (!w.ca_file.empty() && SSL_CTX_load_verify_locations(ep->ssl, w.ca_file.c_str(), nullptr) != 1)
        throw InputError("webhook '" + name + "': ca_file '" + w.ca_file + "': " + ssl_errors());
      SSL_CTX_set_verify(ep->ssl, w.verify_tls ? SSL_VERIFY_PEER : SSL_VERIFY_NONE, nullptr);
    }
    need_dns |= !is_ip_literal(ep->url.host);
    endpoints_.push_back(std::move(ep));
  }
  if (need_dns) {
    // Asynchronous resolution: a blocking getaddrinfo would stall the whole loop.
    dns_ = evdns_base_new(base, EVDNS_BASE_INITIALIZE_NAMESERVERS | EVDNS_BASE_DISABLE_WHEN_INACTIVE);
    if (!dns_) {
      log::get("service")->warn("webhooks: no DNS servers configured; only IP-address URLs will work");
      dns_ = evdns_base_new(base, EVDNS_BASE_DISABLE_WHEN_INACTIVE);
    }
  }
  kick_ = event_new(
      base, -1, 0,
      [](evutil_socket_t, short, void* self) { static_cast<WebhookDispatcher*>(self)->poll(wall_seconds()); },
      this);
  timer_ = event_new(
      base, -1, 0,
      [](evutil_socket_t, short, void* self) { static_cast<WebhookDispatcher*>(self)->poll(wall_seconds()); },
      this);
}

void WebhookDispatcher::check(const ServiceParams& params) {
  std::vector<std::string> names;
  for (const auto& w : params.webhooks) {
    const std::string name = w.queue_name();
    auto named = [&](const std::exception& e) { return InputError("webhook '" + name + "': " + e.what()); };
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw InputError("webhook '" + name + "': two endpoints have this name (give each a distinct name)");
    names.push_back(name);
    try {
      parse_webhook_url(w.url);
      if (!w.secret.empty()) webhook_secret_key(w.secret);  // validates
      for (auto& t : w.events) event_type_from_string(t);
    } catch (const InputError& e) {
      throw named(e);
    }
    if (!w.ca_file.empty() && ::access(w.ca_file.c_str(), R_OK) != 0)
      throw InputError("webhook '" + name + "': ca_file '" + w.ca_file + "' cannot be read");
  }
}

std::vector<WebhookHealth> WebhookDispatcher::health() const {
  std::vector<WebhookHealth> out;
  for (const auto& ep : endpoints_) {
    WebhookHealth h;
    h.name = ep->params.queue_name();
    h.state = ep->disabled ? "disabled" : ep->failing ? "retrying" : "ok";
    h.queued = ep->queue.size();
    h.last_status = ep->last_status;
    h.last_error = ep->last_error;
    out.push_back(std::move(h));
  }
  return out;
}

std::optional<double> parse_retry_after(const std::string& value, double now) {
  std::string v = value;
  v.erase(0, v.find_first_not_of(" \t"));
  v.erase(v.find_last_not_of(" \t") + 1);
  if (v.empty()) return std::nullopt;
  if (v.find_first_not_of("0123456789") == std::string::npos) return v.size() > 9 ? 1e9 : std::stod(v);
  std::tm tm{};
  // IMF-fixdate, e.g. "Sun, 06 Nov 1994 08:49:37 GMT"
  const char* end = strptime(v.c_str(), "%a, %d %b %Y %H:%M:%S GMT", &tm);
  if (!end || *end) return std::nullopt;
  return std::max(0.0, double(timegm(&tm)) - now);
}

WebhookDispatcher::~WebhookDispatcher() {
  shutting_down_ = true;
  for (auto& ep : endpoints_)
    if (ep->conn) evhttp_connection_free(ep->conn);
  for (auto* c : finished_) evhttp_connection_free(c);
  event_free(kick_);
  event_free(timer_);
  if (dns_) evdns_base_free(dns_, 0);
}

void WebhookDispatcher::load_pending() {
  std::vector<std::string> names;
  for (auto& ep : endpoints_) names.push_back(ep->params.queue_name());
  if (size_t n = store_.remove_deliveries_except(names))
    log::get("service")->warn("webhooks: dropped {} queued deliveries of endpoints no longer configured", n);
  size_t loaded = 0;
  for (auto& d : store_.pending_deliveries()) {
    for (auto& ep : endpoints_)
      if (ep->params.queue_name() == d.endpoint) ep->queue.push_back(d), ++loaded;
  }
  counters_.queued = loaded;
  if (loaded)
    log::get("service")->info("webhooks: {} undelivered deliveries from the last run will be retried",
                              loaded);
}

std::vector<WebhookDelivery> WebhookDispatcher::select(const std::vector<Event>& events, double now) const {
  std::vector<WebhookDelivery> out;
  for (const auto& e : events)
    for (const auto& ep : endpoints_) {
      if (!webhook_accepts(ep->params, e)) continue;
      if (ep->disabled) {
        ++counters_.skipped_disabled;  // accounted: /metrics, and the log said it was disabled
        continue;
      }
      out.push_back({ep->params.queue_name(), e.id, 0, now});
    }
  return out;
}

void WebhookDispatcher::enqueue(const std::vector<WebhookDelivery>& deliveries, double now) {
  for (const auto& d : deliveries) {
    for (auto& ep : endpoints_) {
      if (ep->params.queue_name() != d.endpoint) continue;
      ep->queue.push_back(d);
      ++counters_.queued;
      // Bounded queue: beyond it the oldest waiting delivery fails for good.
      while (ep->queue.size() > size_t(std::max(1, params_.webhook_queue_max))) {
        auto it = ep->queue.begin() + (ep->conn ? 1 : 0);
        store_.remove_delivery(it->endpoint, it->event_id);
        log::get("service")->warn("webhook '{}': queue full ({}), event {} dropped", d.endpoint,
                                  params_.webhook_queue_max, it->event_id);
        ep->queue.erase(it);
        --counters_.queued;
        ++counters_.failures;
      }
    }
  }
  poll(now);
}

size_t WebhookDispatcher::queued() const {
  size_t n = 0;
  for (auto& ep : endpoints_) n += ep->queue.size();
  return n;
}

bool WebhookDispatcher::idle(double now) const {
  for (auto& ep : endpoints_)
    if (ep->conn || (!ep->disabled && !ep->queue.empty() && ep->queue.front().next_attempt <= now)) return false;
  return true;
}

void WebhookDispatcher::poll(double now) {
  if (shutting_down_) return;
  for (auto* c : finished_) evhttp_connection_free(c);
  finished_.clear();
  double next_due = INFINITY;
  for (auto& ep : endpoints_) {
    if (ep->conn || ep->queue.empty() || ep->disabled) continue;
    if (ep->queue.front().next_attempt <= now) {
      try {
        start_attempt(*ep, now);
      } catch (const std::exception& e) {
        log::get("service")->error("webhook '{}': {}", ep->params.queue_name(), e.what());
      }
    }
    if (!ep->conn && !ep->queue.empty() && !ep->disabled) next_due = std::min(next_due, ep->queue.front().next_attempt);
  }
  if (std::isfinite(next_due)) {
    double d = std::max(0.001, next_due - now);
    timeval tv{time_t(d), suseconds_t((d - std::floor(d)) * 1e6)};
    event_add(timer_, &tv);
  }
}

void WebhookDispatcher::start_attempt(Endpoint& ep, double now) {
  while (!ep.queue.empty()) {
    WebhookDelivery& d = ep.queue.front();
    auto ev = store_.get(d.event_id);
    if (!ev) {  // deleted by retention meanwhile: nothing left to deliver, a permanent failure
      log::get("service")->warn(
          "webhook '{}': event {} was deleted by retention before it could be delivered", d.endpoint,
          d.event_id);
      store_.remove_delivery(d.endpoint, d.event_id);
      ep.queue.pop_front();
      --counters_.queued;
      ++counters_.failures;
      continue;
    }
    const std::string body = webhook_body(*ev, params_.name);
    const std::string id = "evt_" + std::to_string(ev->id);
    const int64_t ts = int64_t(now);
    bufferevent* bev = nullptr;
    if (ep.url.https) {
      SSL* ssl = SSL_new(ep.ssl);
      SSL_set_tlsext_host_name(ssl, ep.url.host.c_str());
      if (ep.params.verify_tls) {
        if (is_ip_literal(ep.url.host))
          X509_VERIFY_PARAM_set1_ip_asc(SSL_get0_param(ssl), ep.url.host.c_str());
        else
          SSL_set1_host(ssl, ep.url.host.c_str());
      }
      bev = bufferevent_openssl_socket_new(base_, -1, ssl, BUFFEREVENT_SSL_CONNECTING,
                                           BEV_OPT_CLOSE_ON_FREE | BEV_OPT_DEFER_CALLBACKS);
      if (!bev) throw std::runtime_error("cannot create a TLS connection");
      bufferevent_openssl_set_allow_dirty_shutdown(bev, 1);
    }
    ep.bev = bev;
    ep.conn =
        evhttp_connection_base_bufferevent_new(base_, dns_, bev, ep.url.host.c_str(), uint16_t(ep.url.port));
    if (!ep.conn) throw std::runtime_error("cannot create an HTTP connection");
    evhttp_connection_set_timeout(ep.conn, std::max(1, params_.webhook_timeout_s));
    evhttp_connection_set_retries(ep.conn, 0);
    evhttp_connection_set_max_headers_size(ep.conn, 16384);
    evhttp_connection_set_max_body_size(ep.conn, 65536);
    evhttp_request* req = evhttp_request_new(&WebhookDispatcher::on_done, &ep);
    evkeyvalq* h = evhttp_request_get_output_headers(req);
    std::string host = ep.url.host.find(':') != std::string::npos ? "[" + ep.url.host + "]" : ep.url.host;
    if (ep.url.port != (ep.url.https ? 443 : 80)) host += ":" + std::to_string(ep.url.port);
    evhttp_add_header(h, "Host", host.c_str());
    evhttp_add_header(h, "Content-Type", "application/json");
    evhttp_add_header(h, "User-Agent", (std::string("actiond/") + kVersion).c_str());
    evhttp_add_header(h, "Connection", "close");
    evhttp_add_header(h, "webhook-id", id.c_str());
    evhttp_add_header(h, "webhook-timestamp", std::to_string(ts).c_str());
    if (!ep.params.secret.empty())
      evhttp_add_header(h, "webhook-signature", sign_webhook(ep.params.secret, id, ts, body).c_str());
    evbuffer_add(evhttp_request_get_output_buffer(req), body.data(), body.size());
    if (evhttp_make_request(ep.conn, req, EVHTTP_REQ_POST, ep.url.target.c_str()) != 0) {
      // evhttp freed the request; the connection is ours.
      finish_attempt(ep, 0, "cannot send the request");
    }
    return;
  }
}

void WebhookDispatcher::on_done(evhttp_request* req, void* arg) {
  auto& ep = *static_cast<Endpoint*>(arg);
  WebhookDispatcher* self = ep.owner;
  if (self->shutting_down_ || !ep.conn) return;
  int status = req ? evhttp_request_get_response_code(req) : 0;
  std::string error;
  if (status == 0) {
    error = "no response (connection refused, reset or timed out)";
    if (ep.bev) {
      while (unsigned long e = bufferevent_get_openssl_error(ep.bev)) {
        char buf[256];
        ERR_error_string_n(e, buf, sizeof buf);
        error = std::string("TLS: ") + buf;
      }
      // The queued error codes say little ("lib(0)::reason(1)"); the verification result says why.
      if (SSL* ssl = bufferevent_openssl_get_ssl(ep.bev)) {
        const long v = SSL_get_verify_result(ssl);
        if (v != X509_V_OK)
          error = std::string("TLS: certificate not trusted: ") + X509_verify_cert_error_string(v);
      }
    }
  }
  double retry_after = 0;
  if (req && (status == 429 || status == 503))
    if (const char* ra = evhttp_find_header(evhttp_request_get_input_headers(req), "Retry-After"))
      if (auto v = parse_retry_after(ra, wall_seconds())) retry_after = *v;
  try {
    self->finish_attempt(ep, status, error, retry_after);
  } catch (const std::exception& e) {
    log::get("service")->error("webhook '{}': {}", ep.params.queue_name(), e.what());
  }
}

void WebhookDispatcher::finish_attempt(Endpoint& ep, int status, const std::string& error, double retry_after_s) {
  auto lg = log::get("service");
  finished_.push_back(ep.conn);  // freed later, outside its own callback
  ep.conn = nullptr;
  ep.bev = nullptr;
  const double now = wall_seconds();
  WebhookDelivery& d = ep.queue.front();
  const std::string& name = ep.params.queue_name();
  ep.last_status = status;
  ep.last_error = status >= 200 && status < 300 ? "" : status ? "HTTP " + std::to_string(status) : error;
  if (status == 410) {
    // 410 Gone: the receiver will never want deliveries (Standard Webhooks: disable the endpoint).
    // Its queue stays in the store (retried after a restart, if it is still configured); events
    // from now on are not queued for it. The other endpoints are not affected.
    ep.disabled = true;
    ep.failing = true;
    ep.last_error = "HTTP 410 Gone (the receiver asked for no more deliveries)";
    ++counters_.attempt_failures;
    lg->error("webhook '{}': the receiver answered 410 Gone: endpoint disabled until the next start; its {} "
              "queued deliveries stay in the store, new events are not queued for it",
              name, ep.queue.size());
    event_active(kick_, 0, 0);
    return;
  }
  if (status >= 200 && status < 300) {
    store_.remove_delivery(d.endpoint, d.event_id);
    ep.queue.pop_front();
    --counters_.queued;
    ++counters_.delivered;
    if (ep.failing) lg->info("webhook '{}': delivering again", name);
    ep.failing = false;
  } else {
    ++d.attempts;
    ++counters_.attempt_failures;
    const std::string why = status ? "HTTP " + std::to_string(status) : error;
    if (d.attempts >= params_.webhook_max_attempts) {
      lg->error("webhook '{}': event {} given up after {} attempts: {}", name, d.event_id, d.attempts, why);
      store_.remove_delivery(d.endpoint, d.event_id);
      ep.queue.pop_front();
      --counters_.queued;
      ++counters_.failures;
    } else {
      static thread_local std::mt19937 rng{std::random_device{}()};
      double delay = std::min(params_.webhook_backoff_max_s,
                              params_.webhook_backoff_initial_s * std::pow(2.0, d.attempts - 1));
      delay *= std::uniform_real_distribution<double>(0.9, 1.1)(rng);  // spread retries of many events
      // 429 / 503 with Retry-After: wait at least as long as the receiver asked (within a cap).
      if (retry_after_s > 0) delay = std::max(delay, std::min(retry_after_s, params_.webhook_retry_after_max_s));
      d.next_attempt = now + delay;
      store_.update_delivery(d);
      if (!ep.failing)
        lg->warn("webhook '{}': event {} attempt {} failed ({}); retrying in {:.1f} s", name, d.event_id,
                 d.attempts, why, delay);
      else
        lg->debug("webhook '{}': event {} attempt {} failed ({})", name, d.event_id, d.attempts, why);
      ep.failing = true;
    }
  }
  event_active(kick_, 0, 0);
}

}  // namespace actiond::service
