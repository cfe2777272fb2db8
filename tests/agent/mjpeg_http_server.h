// A small Axis-style camera for tests: HTTP on 127.0.0.1 (port chosen by the
// OS) that demands Basic or Digest authentication (RFC 7616 / 2617, MD5,
// qop=auth) and streams multipart/x-mixed-replace MJPEG with Axis 212
// boundaries ("--myboundary"). Each request is recorded so tests can check
// the URL, the scheme used and how often the client retried.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace activelight::agent::testing {

enum class HttpAuth { None, Basic, Digest };

struct ServedRequest {
    std::chrono::steady_clock::time_point at;
    std::string target;         // request-target (path and query)
    std::string authorization;  // the Authorization header, empty when absent
    int status = 0;             // 200 (then streamed), 401, 400 or 404
};

class MjpegHttpServer {
public:
    // Frames are JPEGs of the size asked in the VAPIX query (`resolution=WxH`),
    // 320x240 without one, sent every `framePeriod`.
    MjpegHttpServer(HttpAuth auth, std::string user, std::string password,
                    std::chrono::milliseconds framePeriod = std::chrono::milliseconds(40));
    ~MjpegHttpServer();
    MjpegHttpServer(const MjpegHttpServer&) = delete;
    MjpegHttpServer& operator=(const MjpegHttpServer&) = delete;

    // Binds 127.0.0.1:0 and starts accepting; false (with errno) on failure.
    bool start();
    void stop();
    int port() const { return port_; }
    // "http://USER:PASS@127.0.0.1:PORT/axis-cgi/mjpg/video.cgi" (no credentials when user is empty).
    std::string url(const std::string& user, const std::string& password) const;

    std::vector<ServedRequest> requests() const;
    int framesSent() const { return framesSent_.load(); }

private:
    void acceptLoop();
    void serve(int fd);
    // The status for a request with this Authorization header.
    int authorise(const std::string& method, const std::string& target, const std::string& authorization) const;
    bool digestValid(const std::string& method, const std::string& target, const std::string& header) const;
    void stream(int fd, const std::string& target);
    const std::string& frameFor(int width, int height);

    HttpAuth auth_;
    std::string user_;
    std::string password_;
    std::chrono::milliseconds framePeriod_;
    std::string realm_ = "AXIS_00408C6E5ABC";
    std::string nonce_;
    int listenFd_ = -1;
    int port_ = 0;
    std::atomic<bool> stop_{false};
    std::atomic<int> framesSent_{0};
    std::thread acceptThread_;  // owns listenFd_; starts one thread per connection

    mutable std::mutex mutex_;  // guards requests_, connections_, frames_
    std::vector<ServedRequest> requests_;
    std::vector<std::thread> connections_;
    std::vector<int> connectionFds_;
    std::map<std::pair<int, int>, std::string> frames_;
};

}  // namespace activelight::agent::testing
