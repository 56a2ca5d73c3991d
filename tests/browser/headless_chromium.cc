#include "headless_chromium.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <openssl/evp.h>

namespace panicle3d::browser {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<unsigned char> DecodeBase64(const std::string& text) {
  std::vector<unsigned char> bytes(3 * (text.size() / 4));
  const int n = EVP_DecodeBlock(bytes.data(), reinterpret_cast<const unsigned char*>(text.data()), int(text.size()));
  if (n < 0) throw BrowserError("the screenshot is not base64");
  std::size_t padding = 0;
  for (std::size_t i = text.size(); i > 0 && text[i - 1] == '='; --i) ++padding;
  bytes.resize(std::size_t(n) - padding);
  return bytes;
}

std::string Text(const nlohmann::json& remote_object) {
  if (remote_object.contains("value")) {
    const auto& v = remote_object.at("value");
    return v.is_string() ? v.get<std::string>() : v.dump();
  }
  return remote_object.value("description", remote_object.value("type", std::string("?")));
}

}  // namespace

std::string ChromiumExecutable() {
  const char* configured = std::getenv("PANICLE3D_CHROMIUM");
  const std::string path = configured != nullptr ? configured : "/usr/bin/chromium";
  return access(path.c_str(), X_OK) == 0 ? path : std::string();
}

std::string Unavailable() {
  if (ChromiumExecutable().empty()) {
    return "no Chromium at /usr/bin/chromium (or $PANICLE3D_CHROMIUM): scripts/install-deps.sh installs Debian's "
           "chromium";
  }
  try {
    HeadlessChromium probe(64, 64);
  } catch (const BrowserError& e) {
    return fmt::format("Chromium does not start: {}", e.what());
  }
  return "";
}

namespace {

// Everything execve needs, made before fork: a process with threads (TBB's, in the test
// binary) may not allocate between fork and exec.
struct ChromiumCommand {
  std::vector<std::string> args, env;
  std::vector<char*> argv, envp;
};

ChromiumCommand MakeCommand(const std::string& exe, const fs::path& profile, int width, int height) {
  ChromiumCommand c;
  c.args = {exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--remote-debugging-pipe",
            "--user-data-dir=" + profile.string(),
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-extensions",
            "--hide-scrollbars",
            "--mute-audio",
            fmt::format("--window-size={},{}", width, height),
            "about:blank"};
  // Its scratch files land in the profile, which Stop() removes.
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "TMPDIR=", 7) != 0) c.env.emplace_back(*e);
  }
  c.env.push_back("TMPDIR=" + profile.string());
  for (std::string& a : c.args) c.argv.push_back(a.data());
  for (std::string& e : c.env) c.envp.push_back(e.data());
  c.argv.push_back(nullptr);
  c.envp.push_back(nullptr);
  return c;
}

}  // namespace

HeadlessChromium::HeadlessChromium(int width, int height) {
  const std::string exe = ChromiumExecutable();
  if (exe.empty()) throw BrowserError("no Chromium executable");
  char dir_template[] = "/tmp/panicle3d-chromium-XXXXXX";
  if (mkdtemp(dir_template) == nullptr) throw BrowserError("cannot create a profile folder in /tmp");
  profile_ = dir_template;
  try {
    Launch(exe, width, height);
    const std::string target = Call("Target.createTarget", {{"url", "about:blank"}}, false, 60).at("targetId");
    session_ = Call("Target.attachToTarget", {{"targetId", target}, {"flatten", true}}, false).at("sessionId");
    for (const char* domain : {"Runtime.enable", "Log.enable", "Network.enable", "Page.enable"}) Call(domain);
    Call("Emulation.setDeviceMetricsOverride",
         {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", false}});
  } catch (...) {
    Stop();  // no destructor runs for an object whose constructor threw
    throw;
  }
}

void HeadlessChromium::Launch(const std::string& exe, int width, int height) {
  ChromiumCommand command = MakeCommand(exe, profile_, width, height);
  // One socket pair for both directions: the child's end becomes fd 3 (commands) and fd 4
  // (replies), and send() with MSG_NOSIGNAL turns a browser that died into an error
  // rather than a SIGPIPE. Every descriptor is close-on-exec but the ones dup2 makes.
  int ends[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0) throw BrowserError("cannot create a socket pair");
  socket_ = ends[0];
  const int child_end = fcntl(ends[1], F_DUPFD_CLOEXEC, 10);  // above 4, so moving it cannot clobber it
  close(ends[1]);
  const int null_in = open("/dev/null", O_RDONLY | O_CLOEXEC);
  const int log = open((profile_ / "chromium.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (child_end < 0 || null_in < 0 || log < 0) throw BrowserError("cannot open Chromium's descriptors");
  pid_ = fork();
  if (pid_ == 0) {
    // Its own process group, so that Stop() can end its renderers and GPU process too, and
    // killed with the test if the test dies first.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    dup2(child_end, 3);
    dup2(child_end, 4);
    dup2(null_in, 0);
    dup2(log, 1);
    dup2(log, 2);
    execve(command.argv[0], command.argv.data(), command.envp.data());
    _exit(127);
  }
  close(child_end);
  close(null_in);
  close(log);
  if (pid_ < 0) throw BrowserError("cannot fork");
}

HeadlessChromium::~HeadlessChromium() { Stop(); }

void HeadlessChromium::Stop() {
  // Whether the browser has ended (and been reaped) within `seconds`.
  const auto exited = [this](double seconds) {
    for (int i = 0; i <= int(seconds * 50); ++i) {
      if (waitpid(pid_, nullptr, WNOHANG) != 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  };
  if (pid_ > 0) {
    // Asked first, so that it removes its own scratch files; then told.
    const std::string close_browser = nlohmann::json{{"id", next_id_++}, {"method", "Browser.close"}}.dump() + '\0';
    if (socket_ >= 0) send(socket_, close_browser.data(), close_browser.size(), MSG_NOSIGNAL);
    if (!exited(5)) {
      kill(-pid_, SIGTERM);
      if (!exited(1)) {
        kill(-pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
  }
  if (socket_ >= 0) close(socket_);
  socket_ = -1;
  pid_ = -1;
  std::error_code ignored;
  if (!profile_.empty()) fs::remove_all(profile_, ignored);
  profile_.clear();
}

nlohmann::json HeadlessChromium::ReadMessage(double timeout_s) {
  const auto start = Clock::now();
  for (;;) {
    const std::size_t end = buffer_.find('\0');
    if (end != std::string::npos) {
      const std::string text = buffer_.substr(0, end);
      buffer_.erase(0, end + 1);
      return nlohmann::json::parse(text);
    }
    const double left = timeout_s - Since(start);
    if (left <= 0) throw BrowserError(fmt::format("no reply from Chromium within {:.0f} s", timeout_s));
    pollfd p{socket_, POLLIN, 0};
    const int ready = poll(&p, 1, int(left * 1000) + 1);
    if (ready < 0 && errno != EINTR) throw BrowserError(fmt::format("poll: {}", std::strerror(errno)));
    if (ready <= 0) continue;
    char chunk[1 << 16];
    const ssize_t n = recv(socket_, chunk, sizeof chunk, 0);
    if (n <= 0) {
      std::string tail;
      std::ifstream in(profile_ / "chromium.log");
      for (std::string line; std::getline(in, line);) tail = line;
      throw BrowserError(fmt::format("Chromium closed the pipe (last log line: {})", tail));
    }
    buffer_.append(chunk, std::size_t(n));
  }
}

void HeadlessChromium::Note(const nlohmann::json& event) {
  const std::string method = event.value("method", std::string());
  const nlohmann::json& params = event.contains("params") ? event.at("params") : nlohmann::json::object();
  if (method == "Runtime.consoleAPICalled" && params.value("type", std::string()) == "error") {
    std::string text = "console.error:";
    for (const auto& arg : params.value("args", nlohmann::json::array())) text += " " + Text(arg);
    errors_.push_back(text);
  } else if (method == "Runtime.exceptionThrown") {
    const auto& details = params.at("exceptionDetails");
    errors_.push_back("uncaught: " + (details.contains("exception") ? Text(details.at("exception"))
                                                                    : details.value("text", std::string())));
  } else if (method == "Log.entryAdded" && params.at("entry").value("level", std::string()) == "error") {
    errors_.push_back("log: " + params.at("entry").value("text", std::string()));
  } else if (method == "Network.requestWillBeSent") {
    urls_.push_back(params.at("request").value("url", std::string()));
  } else if (method == "Page.loadEventFired") {
    loaded_ = true;
  }
}

nlohmann::json HeadlessChromium::Call(const std::string& method, const nlohmann::json& params, bool in_page,
                                      double timeout_s) {
  const int id = next_id_++;
  nlohmann::json message = {{"id", id}, {"method", method}, {"params", params}};
  if (in_page) message["sessionId"] = session_;
  const std::string text = message.dump() + '\0';
  for (std::size_t sent = 0; sent < text.size();) {
    const ssize_t n = send(socket_, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) throw BrowserError("Chromium is gone: cannot send it " + method);
    sent += std::size_t(n);
  }
  const auto start = Clock::now();
  for (;;) {
    const nlohmann::json reply = ReadMessage(timeout_s - Since(start));
    if (!reply.contains("id")) {
      Note(reply);
      continue;
    }
    if (reply.at("id") != id) continue;
    if (reply.contains("error")) throw BrowserError(fmt::format("{}: {}", method, reply.at("error").dump()));
    return reply.value("result", nlohmann::json::object());
  }
}

double HeadlessChromium::Open(const std::string& url, const std::string& ready_expression, double timeout_s) {
  const auto start = Clock::now();
  loaded_ = false;
  const nlohmann::json navigated = Call("Page.navigate", {{"url", url}});
  if (navigated.contains("errorText")) {
    throw BrowserError(fmt::format("{}: {}", url, navigated.at("errorText").get<std::string>()));
  }
  while (!loaded_) {
    if (Since(start) > timeout_s) throw BrowserError(fmt::format("{}: no load event within {:.0f} s", url, timeout_s));
    Note(ReadMessage(timeout_s - Since(start)));
  }
  while (Evaluate("Boolean(" + ready_expression + ")") != true) {
    if (Since(start) > timeout_s) {
      throw BrowserError(fmt::format("{}: `{}` not true within {:.0f} s", url, ready_expression, timeout_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return Since(start);
}

nlohmann::json HeadlessChromium::Evaluate(const std::string& expression) {
  const nlohmann::json r = Call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}});
  if (r.contains("exceptionDetails")) {
    throw BrowserError(fmt::format("`{}` threw: {}", expression, r.at("exceptionDetails").dump()));
  }
  return r.at("result").value("value", nlohmann::json());
}

std::vector<unsigned char> HeadlessChromium::Screenshot(bool full_page) {
  nlohmann::json params = {{"format", "png"}};
  if (full_page) {
    const nlohmann::json size =
        Evaluate("[document.documentElement.scrollWidth, document.documentElement.scrollHeight]");
    params["captureBeyondViewport"] = true;
    params["clip"] = {{"x", 0}, {"y", 0}, {"width", size[0]}, {"height", size[1]}, {"scale", 1}};
  }
  return DecodeBase64(Call("Page.captureScreenshot", params).at("data").get<std::string>());
}

}  // namespace panicle3d::browser
