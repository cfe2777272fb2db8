// The test camera: an HTTP/1.0 server with Basic/Digest authentication
// streaming multipart MJPEG the way an Axis 212 does.
#include "mjpeg_http_server.h"

#include "activelight/media/clip.h"

#include <QByteArray>
#include <QCryptographicHash>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include <cctype>
#include <random>

namespace activelight::agent::testing {

namespace {

constexpr std::size_t kMaxRequestBytes = 16 * 1024;
constexpr const char* kPath = "/axis-cgi/mjpg/video.cgi";

std::string md5Hex(const std::string& text)
{
    return QCryptographicHash::hash(QByteArray::fromStdString(text), QCryptographicHash::Md5).toHex().toStdString();
}

bool sendAll(int fd, const std::string& data)
{
    std::size_t sent = 0;
    while (sent < data.size()) {
        const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
        if (n <= 0) {
            return false;
        }
        sent += static_cast<std::size_t>(n);
    }
    return true;
}

// Reads the request head (up to the blank line), bounded in size and time.
std::string readHead(int fd, const std::atomic<bool>& stop)
{
    std::string head;
    char buf[2048];
    while (!stop && head.size() < kMaxRequestBytes && head.find("\r\n\r\n") == std::string::npos) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 100) <= 0) {
            continue;
        }
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) {
            return {};
        }
        head.append(buf, static_cast<std::size_t>(n));
    }
    return head;
}

std::string lower(std::string s)
{
    for (char& c : s) {
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    return s;
}

std::string headerValue(const std::string& head, const std::string& name)
{
    const std::string lowered = lower(head);
    const auto at = lowered.find("\r\n" + lower(name) + ":");
    if (at == std::string::npos) {
        return {};
    }
    auto start = at + 3 + name.size();
    const auto end = head.find("\r\n", start);
    while (start < end && head[start] == ' ') {
        ++start;
    }
    return head.substr(start, end - start);
}

// key=value and key="value" pairs of a Digest Authorization header.
std::map<std::string, std::string> digestFields(const std::string& header)
{
    std::map<std::string, std::string> fields;
    std::size_t pos = header.find(' ');
    while (pos != std::string::npos && pos < header.size()) {
        while (pos < header.size() && (header[pos] == ' ' || header[pos] == ',')) {
            ++pos;
        }
        const auto eq = header.find('=', pos);
        if (eq == std::string::npos) {
            break;
        }
        const std::string key = lower(header.substr(pos, eq - pos));
        std::string value;
        if (eq + 1 < header.size() && header[eq + 1] == '"') {
            const auto close = header.find('"', eq + 2);
            if (close == std::string::npos) {
                break;
            }
            value = header.substr(eq + 2, close - eq - 2);
            pos = close + 1;
        } else {
            const auto comma = header.find(',', eq + 1);
            value = header.substr(eq + 1, comma == std::string::npos ? std::string::npos : comma - eq - 1);
            pos = comma;
        }
        fields[key] = value;
    }
    return fields;
}

}  // namespace

MjpegHttpServer::MjpegHttpServer(HttpAuth auth, std::string user, std::string password,
                                 std::chrono::milliseconds framePeriod)
    : auth_(auth), user_(std::move(user)), password_(std::move(password)), framePeriod_(framePeriod)
{
    std::random_device random;
    nonce_ = md5Hex(std::to_string(random()) + std::to_string(random()));
}

MjpegHttpServer::~MjpegHttpServer() { stop(); }

bool MjpegHttpServer::start()
{
    listenFd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listenFd_ < 0) {
        return false;
    }
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    socklen_t len = sizeof addr;
    if (::bind(listenFd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listenFd_, 16) != 0 ||
        ::getsockname(listenFd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
        ::close(listenFd_);
        listenFd_ = -1;
        return false;
    }
    port_ = ntohs(addr.sin_port);
    acceptThread_ = std::thread([this] { acceptLoop(); });
    return true;
}

void MjpegHttpServer::stop()
{
    stop_ = true;
    if (acceptThread_.joinable()) {
        acceptThread_.join();
    }
    std::vector<std::thread> connections;
    {
        std::lock_guard lock(mutex_);
        for (int fd : connectionFds_) {
            ::shutdown(fd, SHUT_RDWR);
        }
        connections.swap(connections_);
    }
    for (auto& t : connections) {
        t.join();
    }
    if (listenFd_ >= 0) {
        ::close(listenFd_);
        listenFd_ = -1;
    }
}

std::string MjpegHttpServer::url(const std::string& user, const std::string& password) const
{
    const std::string credentials = user.empty() ? std::string() : user + ":" + password + "@";
    return "http://" + credentials + "127.0.0.1:" + std::to_string(port_) + kPath;
}

std::vector<ServedRequest> MjpegHttpServer::requests() const
{
    std::lock_guard lock(mutex_);
    return requests_;
}

void MjpegHttpServer::acceptLoop()
{
    while (!stop_) {
        pollfd p{listenFd_, POLLIN, 0};
        if (::poll(&p, 1, 50) <= 0) {
            continue;
        }
        const int fd = ::accept4(listenFd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (fd < 0) {
            continue;
        }
        std::lock_guard lock(mutex_);
        connectionFds_.push_back(fd);
        connections_.emplace_back([this, fd] { serve(fd); });
    }
}

int MjpegHttpServer::authorise(const std::string& method, const std::string& target,
                               const std::string& authorization) const
{
    if (auth_ == HttpAuth::None) {
        return 200;
    }
    if (auth_ == HttpAuth::Basic) {
        const std::string expected =
            "Basic " + QByteArray::fromStdString(user_ + ":" + password_).toBase64().toStdString();
        return authorization == expected ? 200 : 401;
    }
    return authorization.rfind("Digest ", 0) == 0 && digestValid(method, target, authorization) ? 200 : 401;
}

bool MjpegHttpServer::digestValid(const std::string& method, const std::string& target,
                                  const std::string& header) const
{
    auto f = digestFields(header);
    if (f["username"] != user_ || f["realm"] != realm_ || f["nonce"] != nonce_ || f["uri"] != target ||
        f["qop"] != "auth" || f["nc"].empty() || f["cnonce"].empty()) {
        return false;
    }
    if (!f["algorithm"].empty() && f["algorithm"] != "MD5") {
        return false;
    }
    const std::string ha1 = md5Hex(user_ + ":" + realm_ + ":" + password_);
    const std::string ha2 = md5Hex(method + ":" + target);
    const std::string expected = md5Hex(ha1 + ":" + nonce_ + ":" + f["nc"] + ":" + f["cnonce"] + ":auth:" + ha2);
    return lower(f["response"]) == expected;
}

void MjpegHttpServer::serve(int fd)
{
    const std::string head = readHead(fd, stop_);
    const auto lineEnd = head.find("\r\n");
    const std::string line = head.substr(0, lineEnd);
    const auto sp1 = line.find(' ');
    const auto sp2 = line.find(' ', sp1 == std::string::npos ? 0 : sp1 + 1);
    ServedRequest request;
    request.at = std::chrono::steady_clock::now();
    int status = 400;
    if (sp1 != std::string::npos && sp2 != std::string::npos) {
        const std::string method = line.substr(0, sp1);
        request.target = line.substr(sp1 + 1, sp2 - sp1 - 1);
        request.authorization = headerValue(head, "Authorization");
        status = request.target.rfind(kPath, 0) != 0 ? 404 : authorise(method, request.target, request.authorization);
    }
    request.status = status;
    {
        std::lock_guard lock(mutex_);
        requests_.push_back(request);
    }
    if (status == 200) {
        stream(fd, request.target);
    } else {
        std::string response = "HTTP/1.0 " + std::to_string(status) +
                               (status == 401 ? " Unauthorized" : status == 404 ? " Not Found" : " Bad Request") +
                               "\r\nContent-Type: text/html\r\nContent-Length: 0\r\n";
        if (status == 401 && auth_ == HttpAuth::Digest) {
            response += "WWW-Authenticate: Digest realm=\"" + realm_ + "\", nonce=\"" + nonce_ +
                        "\", algorithm=MD5, qop=\"auth\"\r\n";
        } else if (status == 401) {
            response += "WWW-Authenticate: Basic realm=\"" + realm_ + "\"\r\n";
        }
        (void)sendAll(fd, response + "\r\n");
    }
    std::lock_guard lock(mutex_);
    std::erase(connectionFds_, fd);
    ::close(fd);
}

void MjpegHttpServer::stream(int fd, const std::string& target)
{
    int width = 320;
    int height = 240;
    if (const auto at = target.find("resolution="); at != std::string::npos) {
        if (std::sscanf(target.c_str() + at + 11, "%dx%d", &width, &height) != 2 || width < 16 || height < 16 ||
            width > 2048 || height > 2048) {
            width = 320;
            height = 240;
        }
    }
    const std::string& jpeg = frameFor(width, height);
    if (!sendAll(fd, "HTTP/1.0 200 OK\r\nCache-Control: no-cache\r\nPragma: no-cache\r\n"
                     "Content-Type: multipart/x-mixed-replace;boundary=myboundary\r\n\r\n")) {
        return;
    }
    while (!stop_) {
        const std::string part = "--myboundary\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                                 std::to_string(jpeg.size()) + "\r\n\r\n" + jpeg + "\r\n";
        if (!sendAll(fd, part)) {
            return;  // the client went away
        }
        ++framesSent_;
        std::this_thread::sleep_for(framePeriod_);
    }
}

const std::string& MjpegHttpServer::frameFor(int width, int height)
{
    std::lock_guard lock(mutex_);
    auto& jpeg = frames_[{width, height}];
    if (jpeg.empty()) {
        cv::Mat image(height, width, CV_8UC3, cv::Scalar(40, 40, 40));
        cv::circle(image, {width / 2, height / 2}, height / 8, cv::Scalar(0, 0, 255), -1);
        jpeg = media::encodeJpeg(image, 70).value();
    }
    return jpeg;
}

}  // namespace activelight::agent::testing
